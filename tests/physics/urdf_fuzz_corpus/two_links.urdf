<robot name="r">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="wheel"><inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.03"/></geometry></collision></link>
  <joint name="j" type="continuous"><parent link="base"/><child link="wheel"/><origin xyz="0 0.15 0"/><axis xyz="0 1 0"/><dynamics damping="0.1" friction="0.01"/></joint>
</robot>
