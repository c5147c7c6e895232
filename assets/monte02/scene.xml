<!-- Monte02 on a floor: for viewing the robot and for its stability test. Task scenes in
     assets/tasks/ include monte02.xml the same way. -->
<mujoco model="monte02_scene">
  <include file="monte02.xml"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.8 0.8 0.8 1"/>
  </worldbody>
</mujoco>
