<!-- A 0.1 m box dropped from 1 m onto a plane: the MuJoCo smoke test's scene. -->
<mujoco model="drop_box">
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="box" pos="0 0 1">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="box" size="0.05 0.05 0.05" mass="0.5" rgba="0.9 0.3 0.1 1"/>
    </body>
  </worldbody>
</mujoco>
