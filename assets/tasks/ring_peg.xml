<!-- Ring Peg (IE): a ring lies on the table; the peg stands near the robot or far across the
     table, where it must first be brought closer: the long table lets the robot drive along it
     to the far peg. Placement: catalog.json. -->
<mujoco model="ring_peg">
  <include file="../monte02/monte02.xml"/>
  <!-- No creep of a held ring through the jaws during the long drive to a far peg. -->
  <option noslip_iterations="4"/>
  <default>
    <default class="furniture">
      <geom type="box" rgba="0.55 0.4 0.28 1" condim="4" friction="1 0.01 0.001"/>
    </default>
    <!-- Collision bits: 1 scenery and objects (the default), 2 the robot (contype 2,
         conaffinity 1). The ring's capsules (4) meet only the robot and what they must go
         round (bit 8, the peg): on the table they would touch it with 2 contacts each, 20 in
         all. The ring rests on five small feet inside its capsules instead (one contact
         each); they are in group 3, so neither drawn nor seen. -->
    <default class="ring_seg">
      <geom type="capsule" size="0.007 0.0124" rgba="0.85 0.2 0.6 1" mass="0.002" contype="4" conaffinity="10"/>
    </default>
    <default class="ring_foot">
      <geom type="sphere" size="0.007" mass="0.0001" group="3"/>
    </default>
  </default>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.78 0.78 0.76 1"/>
    <body name="table" pos="0.85 0 0">
      <geom name="table_top" class="furniture" pos="0 0 0.73" size="0.4 1.2 0.02"/>
      <geom class="furniture" pos="0.35 1.15 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="0.35 -1.15 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.35 1.15 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.35 -1.15 0.355" size="0.025 0.025 0.355"/>
    </body>
    <!-- A ring of ten capsules (a torus MuJoCo can collide as a hollow shape) with an upright tab
         on its right side to grasp it by, resting on five feet. -->
    <body name="ring" pos="0.55 -0.02 0.758">
      <freejoint/>
      <geom name="ring_seg0" class="ring_seg" pos="0.0350 0.0000 0" quat="0.50000 -0.50000 0.50000 0.50000"/>
      <geom name="ring_seg1" class="ring_seg" pos="0.0283 0.0206 0" quat="0.32102 -0.63004 0.32102 0.63004"/>
      <geom name="ring_seg2" class="ring_seg" pos="0.0108 0.0333 0" quat="0.11062 -0.69840 0.11062 0.69840"/>
      <geom name="ring_seg3" class="ring_seg" pos="-0.0108 0.0333 0" quat="-0.11062 -0.69840 -0.11062 0.69840"/>
      <geom name="ring_seg4" class="ring_seg" pos="-0.0283 0.0206 0" quat="-0.32102 -0.63004 -0.32102 0.63004"/>
      <geom name="ring_seg5" class="ring_seg" pos="-0.0350 0.0000 0" quat="-0.50000 -0.50000 -0.50000 0.50000"/>
      <geom name="ring_seg6" class="ring_seg" pos="-0.0283 -0.0206 0" quat="-0.63004 -0.32102 -0.63004 0.32102"/>
      <geom name="ring_seg7" class="ring_seg" pos="-0.0108 -0.0333 0" quat="-0.69840 -0.11062 -0.69840 0.11062"/>
      <geom name="ring_seg8" class="ring_seg" pos="0.0108 -0.0333 0" quat="-0.69840 0.11062 -0.69840 -0.11062"/>
      <geom name="ring_tab" type="box" pos="0 -0.06 0.02" size="0.012 0.02 0.022" rgba="0.85 0.2 0.6 1" mass="0.003" condim="6" friction="2 0.1 0.01"/>
      <geom name="ring_seg9" class="ring_seg" pos="0.0283 -0.0206 0" quat="-0.63004 0.32102 -0.63004 -0.32102"/>
      <geom class="ring_foot" pos="0.0350 0.0000 0"/>
      <geom class="ring_foot" pos="0.0108 0.0333 0"/>
      <geom class="ring_foot" pos="-0.0283 0.0206 0"/>
      <geom class="ring_foot" pos="-0.0283 -0.0206 0"/>
      <geom class="ring_foot" pos="0.0108 -0.0333 0"/>
    </body>
    <body name="peg" pos="0.6 -0.2 0.76">
      <freejoint/>
      <geom name="peg_base" type="box" contype="9" size="0.05 0.05 0.01" rgba="0.3 0.3 0.32 1" mass="0.3"/>
      <geom name="peg_post" type="cylinder" contype="9" pos="0 0 0.05" size="0.012 0.04" rgba="0.2 0.6 0.9 1" mass="0.03"/>
      <geom name="peg_handle" type="box" pos="-0.055 0 0.02" size="0.005 0.03 0.02" rgba="0.3 0.3 0.32 1" mass="0.01"/>
    </body>
    <!-- Clutter for the wide randomization level (asa_robot::scene::DISTRACTORS): parked far
         away unless a scene's draw stands one on free surface. -->
    <body name="distractor_box" pos="40 40 0.03">
      <freejoint/>
      <geom name="distractor_box" type="box" size="0.03 0.03 0.03" rgba="0.15 0.55 0.5 1" mass="0.1"/>
    </body>
    <body name="distractor_can" pos="41 40 0.045">
      <freejoint/>
      <geom name="distractor_can" type="cylinder" size="0.035 0.045" rgba="0.5 0.3 0.6 1" mass="0.1"/>
    </body>
    <body name="distractor_bar" pos="42 40 0.02">
      <freejoint/>
      <geom name="distractor_bar" type="capsule" size="0.02 0.05" quat="0.7071 0 0.7071 0" rgba="0.4 0.45 0.3 1" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>
