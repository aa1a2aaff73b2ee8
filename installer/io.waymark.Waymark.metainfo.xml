<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>io.waymark.Waymark</id>
  <name>Waymark</name>
  <summary>Teach-free setup and precise pick/place for mobile manipulators</summary>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>GPL-3.0-or-later</project_license>
  <description>
    <p>Waymark guides a technician through stereo and hand-eye calibration and marker-to-object
    map creation at a new workstation, and lets an operator run visual-servoing pick/place jobs.</p>
  </description>
  <launchable type="desktop-id">waymark.desktop</launchable>
</component>
