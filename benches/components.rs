//! Component benchmarks (criterion): the operations the planner calls millions of times.
//! `cargo bench --bench components`; figures in BENCHMARKS.md.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use dexcore::grasp::{Contact, GraspAnalyzer};
use dexcore::manipulation::PlanningWorld;
use dexcore::manipulation::{solve, GraspGenerator, SolveOptions};
use dexcore::math::{Point3, Real, Vector3};
use dexcore::path::{check_motion, PathKind, Resolution, Scratch};
use dexcore::scene::Sampler;
use dexcore::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scene(text_edit: impl Fn(String) -> String) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sphere.toml");
    let text = text_edit(std::fs::read_to_string(&path).unwrap());
    Scene::from_toml(&text, &path).unwrap()
}

/// Four contacts on a sphere of radius 0.035, spread like the thesis's grasps.
fn four_contacts() -> Vec<Contact> {
    [(0.3, 0.0), (1.9, 1.6), (1.7, 3.3), (1.2, 4.8)]
        .iter()
        .map(|&(theta, phi): &(Real, Real)| {
            let n = Vector3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            Contact { point: Point3::from(n * 0.035), normal: n }
        })
        .collect()
}

fn force_closure(c: &mut Criterion) {
    let s = scene(|t| t);
    let model = s.contact_model;
    let contacts = four_contacts();
    let centre = Point3::origin();
    let mut fc = GraspAnalyzer::new();
    assert!(fc.all_sub_grasps_force_closure(&model, &centre, &contacts));
    c.bench_function("force_closure/4 contacts x 8 edges", |b| {
        b.iter(|| fc.is_force_closure(&model, &centre, black_box(&contacts)))
    });
    c.bench_function("force_closure/4 sub-grasps of 3 contacts", |b| {
        b.iter(|| fc.all_sub_grasps_force_closure(&model, &centre, black_box(&contacts)))
    });
    c.bench_function("force_closure/epsilon quality, 32 wrenches", |b| {
        b.iter(|| fc.epsilon_quality(&model, &centre, black_box(&contacts)))
    });
}

/// A valid grasp configuration of the sphere scene with its object meshed to ~2000 triangles.
fn grasped() -> (Scene, PlanningWorld, dexcore::config::Configuration) {
    let s = scene(|t| {
        t.replace(
            "shape = { type = \"sphere\", radius = 0.035 }",
            "shape = { type = \"sphere\", radius = 0.035 }\ntolerance = 1.2e-4",
        )
    });
    let world = PlanningWorld::new(&s);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut scratch = Scratch::default();
    let config = {
        let mut g = GraspGenerator::new(&world);
        (0..10_000).find_map(|_| g.attempt_at(&s.start.object_pose, &mut rng, &mut scratch)).unwrap()
    };
    (s, world, config)
}

fn collision(c: &mut Criterion) {
    let (s, world, config) = grasped();
    let triangles = s.object.surface.triangle_count();
    let mut links = Vec::new();
    world.link_poses(&config.joints, &mut links);
    let holding = config.holding();
    assert!(world.checker.check(&config.object_pose, &links, &holding).is_none());
    c.bench_function(&format!("collision/full hand vs {triangles}-triangle object"), |b| {
        b.iter(|| world.checker.check(black_box(&config.object_pose), &links, &holding))
    });
}

fn kinematics(c: &mut Criterion) {
    let (_s, world, config) = grasped();
    let finger = &world.hand.fingers[0];
    let contact = config.contacts[0].unwrap();
    let (p, n) = world.contact_in_world(&config.object_pose, &contact);
    let mut q = [0.0; 3];
    assert!(finger.inverse_contact(&p, &n, &mut q));
    c.bench_function("kinematics/finger IK (closed form)", |b| {
        b.iter(|| finger.inverse_contact(black_box(&p), &n, &mut q))
    });
    c.bench_function("kinematics/finger FK (3 links)", |b| {
        let mut out = [dexcore::math::Isometry3::identity(); 3];
        b.iter(|| finger.forward(black_box(&q), &mut out))
    });
}

fn surface(c: &mut Criterion) {
    let (s, world, config) = grasped();
    let surface = &s.object.surface;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    c.bench_function("surface/sample (area-weighted)", |b| b.iter(|| surface.sample(&mut rng)));
    let (centre, radius) = world.hand.fingers[0].reach_sphere();
    let local = config.object_pose.inverse_transform_point(&centre);
    let mut scratch = Vec::new();
    c.bench_function("surface/sample in a finger's reach ball, facing it", |b| {
        b.iter(|| surface.sample_in_ball(&local, radius, Some(&local), &mut rng, &mut scratch))
    });
    c.bench_function("surface/project a point", |b| {
        b.iter(|| surface.project(black_box(&Point3::new(0.01, 0.02, 0.05))))
    });
}

fn planner(c: &mut Criterion) {
    let (s, world, _) = grasped();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut scratch = Scratch::default();
    let mut g = GraspGenerator::new(&world);
    let a = (0..10_000).find_map(|_| g.attempt_at(&s.start.object_pose, &mut rng, &mut scratch)).unwrap();
    let b = (0..10_000).find_map(|_| g.attempt_at(&s.start.object_pose, &mut rng, &mut scratch)).unwrap();
    c.bench_function("planner/GS_n local path check, same pose, two random grasps", |bench| {
        bench.iter(|| check_motion(&world, &mut scratch, &a, &b, PathKind::Gsn, &Resolution::default()))
    });
    c.bench_function("planner/one valid GS_n configuration at the start pose", |bench| {
        bench.iter(|| loop {
            if let Some(q) = g.attempt_at(&s.start.object_pose, &mut rng, &mut scratch) {
                break q;
            }
        })
    });
    for sampler in [Sampler::PoseFirst, Sampler::GraspFirst] {
        let mut g = GraspGenerator::new(&world);
        g.set_sampler(sampler);
        c.bench_function(&format!("planner/one valid random GS_n configuration, {}", sampler.name()), |bench| {
            bench.iter(|| loop {
                if let Some(q) = g.attempt(&mut rng, &mut scratch) {
                    break q;
                }
            })
        });
    }
    let sphere = scene(|t| t);
    let mut group = c.benchmark_group("solve");
    group.sample_size(10);
    group.bench_function("sphere, seed 1", |bench| {
        bench
            .iter(|| solve(&sphere, &SolveOptions { seed: Some(1), time_limit: Some(30.0), ..SolveOptions::default() }))
    });
    group.finish();
}

criterion_group!(benches, force_closure, collision, kinematics, surface, planner);
criterion_main!(benches);
