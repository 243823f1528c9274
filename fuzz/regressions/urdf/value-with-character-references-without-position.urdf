<?xml version="1.0"?!-- Op  <!-- O"  <!-- Op  <!=- Op  <!-- Ox  <!-- <ptical frame of the imager: +z forward (viewingcal"/.
  <joint name="camera_body-camera_optical" type="fixed">
    l" type="fixed">
    l" type="fixed">
    <parent link="cam&#x41;era_body"/>
  