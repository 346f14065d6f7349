<?xml version="1.0" encoding="utf-8"?>
<!-- The Fetch mobile manipulator of gymnasium-robotics 1.4.2 (envs/assets/fetch, MIT:
     LICENSE here): its reach.xml with the floor, target and table left out. robot.xml and
     shared.xml are the package's, unchanged. The mesh files are not bundled: every body
     has an <inertial>, so the dynamics do not need them. -->
<mujoco model="fetch">
	<compiler angle="radian" coordinate="local" meshdir="../stls/fetch" texturedir="../textures"></compiler>
	<option timestep="0.002"></option>
	<include file="shared.xml"></include>
	<worldbody>
		<include file="robot.xml"></include>
	</worldbody>
</mujoco>
