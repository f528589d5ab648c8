<!--
  The Allegro-like right hand of allegro.urdf in MJCF (MuJoCo's format): the same joints,
  limits and collision shapes, so that both descriptions load to the same kinematics (a
  test compares them). The numbers and their sources are given in allegro.urdf.

  Angles are in degrees (MuJoCo's default; `angle` is stated anyway): joint ranges are the
  URDF's radians converted, the index finger's 5 degree tilt an `axisangle`, the ring
  finger's a quaternion, the thumb base's rpy (0, -95, -90) an `euler` about fixed axes
  (eulerseq "XYZ", URDF's convention). Joint classes carry axes and ranges; the thumb's base
  link is a capsule given by `fromto`.
-->
<mujoco model="allegro">
  <compiler angle="degree" eulerseq="XYZ"/>
  <default>
    <default class="allegro">
      <joint axis="0 1 0"/>
      <geom type="capsule"/>
      <default class="base">
        <joint axis="0 0 1" range="-26.92901637114869 26.92901637114869"/>
        <geom size="0.0098 0.0082" pos="0 0 0.0082"/>
      </default>
      <default class="proximal">
        <joint range="-11.229972784564136 92.24620501606255"/>
        <geom size="0.0098 0.023" pos="0 0 0.027"/>
      </default>
      <default class="medial">
        <joint range="-9.969465635276324 97.91848718785769"/>
        <geom size="0.0098 0.0152" pos="0 0 0.0192"/>
      </default>
      <default class="distal">
        <joint range="-13.006141949469688 92.7045712521672"/>
        <geom size="0.012 0.01035" pos="0 0 0.01635"/>
      </default>
      <default class="tip">
        <geom type="sphere" size="0.012"/>
      </default>
      <default class="thumb_base">
        <joint axis="-1 0 0" range="15.068790011940651 79.98490820026292"/>
      </default>
      <default class="thumb_proximal">
        <joint axis="0 0 1" range="-6.016056848873644 66.63499157371474"/>
        <geom size="0.0098 0.00885" pos="0 0 0.00885"/>
      </default>
      <default class="thumb_medial">
        <joint range="-10.828902327972559 94.19426151950734"/>
        <geom size="0.0098 0.0217" pos="0 0 0.0257"/>
      </default>
      <default class="thumb_distal">
        <joint range="-9.281916281119337 98.49144498298851"/>
        <geom size="0.012 0.01815" pos="0 0 0.02415"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="allegro">
      <geom type="box" size="0.0204 0.0565 0.0475" pos="-0.0093 0 -0.0475"/>
      <!-- index finger -->
      <body name="ff_base" pos="0 0.0435 -0.001542" axisangle="1 0 0 -5">
        <joint name="ffj0" class="base"/>
        <geom class="base"/>
        <body name="ff_proximal" pos="0 0 0.0164">
          <joint name="ffj1" class="proximal"/>
          <geom class="proximal"/>
          <body name="ff_medial" pos="0 0 0.054">
            <joint name="ffj2" class="medial"/>
            <geom class="medial"/>
            <body name="ff_distal" pos="0 0 0.0384">
              <joint name="ffj3" class="distal"/>
              <geom class="distal"/>
              <body name="ff_tip" pos="0 0 0.0267">
                <geom class="tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- middle finger -->
      <body name="mf_base" pos="0 0 0.0007">
        <joint name="mfj0" class="base"/>
        <geom class="base"/>
        <body name="mf_proximal" pos="0 0 0.0164">
          <joint name="mfj1" class="proximal"/>
          <geom class="proximal"/>
          <body name="mf_medial" pos="0 0 0.054">
            <joint name="mfj2" class="medial"/>
            <geom class="medial"/>
            <body name="mf_distal" pos="0 0 0.0384">
              <joint name="mfj3" class="distal"/>
              <geom class="distal"/>
              <body name="mf_tip" pos="0 0 0.0267">
                <geom class="tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- ring finger -->
      <body name="rf_base" pos="0 -0.0435 -0.001542" quat="0.9990482215818578 0.043619387365336 0 0">
        <joint name="rfj0" class="base"/>
        <geom class="base"/>
        <body name="rf_proximal" pos="0 0 0.0164">
          <joint name="rfj1" class="proximal"/>
          <geom class="proximal"/>
          <body name="rf_medial" pos="0 0 0.054">
            <joint name="rfj2" class="medial"/>
            <geom class="medial"/>
            <body name="rf_distal" pos="0 0 0.0384">
              <joint name="rfj3" class="distal"/>
              <geom class="distal"/>
              <body name="rf_tip" pos="0 0 0.0267">
                <geom class="tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- thumb -->
      <body name="th_base" pos="-0.0182 0.019333 -0.045987" euler="0 -95 -90">
        <joint name="thj0" class="thumb_base"/>
        <geom size="0.01" fromto="0 0 0 -0.0216 0.004 0.03192"/>
        <body name="th_proximal" pos="-0.027 0.005 0.0399">
          <joint name="thj1" class="thumb_proximal"/>
          <geom class="thumb_proximal"/>
          <body name="th_medial" pos="0 0 0.0177">
            <joint name="thj2" class="thumb_medial"/>
            <geom class="thumb_medial"/>
            <body name="th_distal" pos="0 0 0.0514">
              <joint name="thj3" class="thumb_distal"/>
              <geom class="thumb_distal"/>
              <body name="th_tip" pos="0 0 0.0423">
                <geom class="tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The thumb's proximal link lies within a few millimetres of the palm box over its whole range. -->
    <exclude body1="palm" body2="th_proximal"/>
  </contact>
</mujoco>
