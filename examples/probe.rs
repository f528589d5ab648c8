use dexcore::manipulation::GraspGenerator;
use dexcore::path::{check_motion, Motion, PathKind, Resolution, Scratch, World};
use dexcore::Scene;
use rand::SeedableRng;
use std::collections::HashMap;

fn main() {
    let path = std::env::args().nth(1).unwrap_or("scenes/sphere.toml".into());
    let scene = Scene::load(std::path::Path::new(&path)).unwrap();
    let world = World::new(&scene);
    let mut g = GraspGenerator::new(&world);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut s = Scratch::default();
    let mut configs = vec![];
    while configs.len() < 200 {
        if let Some(c) = g.attempt_at(&scene.start.object_pose, &mut rng, &mut s) { configs.push(c); }
    }
    let mut reasons: HashMap<String, usize> = HashMap::new();
    let mut fracs = vec![];
    for i in 0..100 {
        let (a, b) = (&configs[2 * i], &configs[2 * i + 1]);
        match check_motion(&world, &mut s, a, b, PathKind::Gsn, &Resolution::default()) {
            Motion::Valid => {
                *reasons.entry("valid".into()).or_default() += 1;
                // Regrasp each differing finger from a alone.
                for f in 0..4 {
                    let mut target = a.clone();
                    target.contacts[f] = b.contacts[f];
                    let ok = world.place_and_check(&mut target, &mut s);
                    if ok.is_err() { *reasons.entry(format!("target {:?}", ok.err().map(|r| match r { dexcore::path::Invalid::Collision(c) => format!("collision {} {}", c.a, c.b), o => format!("{o:?}")}))).or_default() += 1; continue; }
                    let r = dexcore::manipulation::regrasp::plan_regrasp(&world, &mut s, a, f, &b.contacts[f].unwrap(), &Resolution::default(), &mut rng, None);
                    *reasons.entry(format!("regrasp {:?}", r.map(|r| r.configurations.len() > 0))).or_default() += 1;
                }
            }
            Motion::Blocked { reason, fraction, .. } => { fracs.push(fraction); *reasons.entry(format!("{:?}", reason.map(|r| match r { dexcore::path::Invalid::Collision(_) => "collision".to_string(), o => format!("{o:?}")}))).or_default() += 1 }
        }
    }
    println!("same pose, random grasps: {reasons:?}");
    fracs.sort_by(f64::total_cmp);
    println!("median blocked fraction {:?}", fracs.get(fracs.len() / 2));
}
