<?xml version='1.0' encoding='UTF-8'?>
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="Drum temperatures" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="Drum temperatures: estimate vs truth (deg C)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/brake/drum_temperature/steer/temperature" color="#1f77b4"/>
       <curve name="/brake/drum_temperature/drive/temperature" color="#ff7f0e"/>
       <curve name="/brake/drum_temperature/trailer/temperature" color="#2ca02c"/>
       <curve name="/truth/drum_temperature/steer/temperature" color="#d62728"/>
       <curve name="/truth/drum_temperature/drive/temperature" color="#9467bd"/>
       <curve name="/truth/drum_temperature/trailer/temperature" color="#8c564b"/>
      </plot>
     </DockArea>
     <DockArea name="Test-rig thermocouples (deg C)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/test_rig/drum_temperature/steer_1/temperature" color="#1f77b4"/>
       <curve name="/test_rig/drum_temperature/steer_2/temperature" color="#ff7f0e"/>
       <curve name="/test_rig/drum_temperature/drive_1/temperature" color="#2ca02c"/>
       <curve name="/test_rig/drum_temperature/drive_2/temperature" color="#d62728"/>
       <curve name="/test_rig/drum_temperature/drive_3/temperature" color="#9467bd"/>
       <curve name="/test_rig/drum_temperature/drive_4/temperature" color="#8c564b"/>
       <curve name="/test_rig/drum_temperature/trailer_1/temperature" color="#e377c2"/>
       <curve name="/test_rig/drum_temperature/trailer_2/temperature" color="#7f7f7f"/>
       <curve name="/test_rig/drum_temperature/trailer_3/temperature" color="#bcbd22"/>
       <curve name="/test_rig/drum_temperature/trailer_4/temperature" color="#17becf"/>
       <curve name="/test_rig/drum_temperature/trailer_5/temperature" color="#1ac938"/>
       <curve name="/test_rig/drum_temperature/trailer_6/temperature" color="#f14cc1"/>
      </plot>
     </DockArea>
     <DockArea name="Predicted drum temperature at the horizon (deg C)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/advice/drum_temperature_predicted/steer/temperature" color="#1f77b4"/>
       <curve name="/advice/drum_temperature_predicted/drive/temperature" color="#ff7f0e"/>
       <curve name="/advice/drum_temperature_predicted/trailer/temperature" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab tab_name="Vehicle and advice" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.200000;0.200000;0.200000;0.200000;0.200000" count="5">
     <DockArea name="Speed (m/s)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/signals/wheel_speed_mps/data" color="#1f77b4"/>
       <curve name="/signals/tacho_speed_mps/data" color="#ff7f0e"/>
       <curve name="/truth/speed/data" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="Road grade: estimate vs truth">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/brake/estimate/grade/position" color="#1f77b4"/>
       <curve name="/truth/grade/data" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="Safe distance to fade (m)">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/advice/safe_distance/range" color="#1f77b4"/>
      </plot>
     </DockArea>
     <DockArea name="Gear: engaged, recommended, truth">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/signals/current_gear/data" color="#1f77b4"/>
       <curve name="/advice/recommended_gear/data" color="#ff7f0e"/>
       <curve name="/truth/gear/data" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="Engine speed (rad/s), torque fractions">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0" right="1" bottom="0" top="1"/>
       <limitY/>
       <curve name="/signals/engine_speed_rad_s/data" color="#1f77b4"/>
       <curve name="/signals/actual_engine_torque_fraction/data" color="#ff7f0e"/>
       <curve name="/signals/retarder_torque_fraction/data" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="DataLoad MCAP"/>
  <plugin ID="DataLoad ROS2 bags"/>
 </Plugins>
 <previouslyLoaded_Datafiles/>
 <customMathEquations/>
 <snippets/>
</root>
