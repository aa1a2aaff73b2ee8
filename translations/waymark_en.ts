<?xml version='1.0' encoding='utf-8'?>
<!DOCTYPE TS>
<TS version="2.1" language="en_US">
<context>
    <name>waymark::widgets::AboutDialog</name>
    <message>
        <source>About Waymark</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&lt;h3&gt;Waymark %1&lt;/h3&gt;&lt;p&gt;Teach-free setup and precise pick/place for mobile manipulators.&lt;/p&gt;</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Built with:</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::CalibrationPage</name>
    <message>
        <source>Stereo pair</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Hand-eye</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::HandEyeCalibrationPage</name>
    <message>
        <source>Hand-eye calibration — coming with the calibration wizard</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>This page will move the robot through a set of poses around the calibration plate, capture the plate in each, and compute where the camera sits on the flange (flange_from_camera). It will show the residuals per pose in mm and degrees, the poses it rejected and why, and the history of earlier hand-eye calibrations.</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::HistoryPage</name>
    <message>
        <source>History — coming with the database</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Here reviewers will browse every stereo and hand-eye calibration with its metrics, every map with its observations, and the log of every job with its support points, filtered by workstation and date.</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::ImageView</name>
    <message>
        <source>Waiting for images…</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::JobsPage</name>
    <message>
        <source>Pick/place jobs — coming with the servoing jobs</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Here the operator will start a pick/place job between two workstations, follow each support point and the final grip in the live images and in the 3D view, and stop the robot at any time. Until then the page shows the live camera pair and the cell.</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::gui::MainWindow</name>
    <message>
        <source>Waymark %1</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Workstations</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Calibration</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Maps</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Jobs</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>History</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;File</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Settings…</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Go</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Workstations</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Calibration</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Maps</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Jobs</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;History</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;Help</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>&amp;About Waymark</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>streaming</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>open</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>closed</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>error: %1</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Cameras: real pair selected (%1, %2) but not implemented yet — simulated (%3), %4</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Cameras: simulated (%1), %2</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Robot: real robot selected (%1) but not implemented yet — simulated, not connected</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Robot: simulated (nominal UR10 kinematics), not connected</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Database: %1</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Simulated demo workstation: %1

%2</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Part: %1 (%2 × %3 × %4 mm)</source>
        <translation type="unfinished" />
    </message>
    <message numerus="yes">
        <source>%n marker(s)</source>
        <translation>
            <numerusform>%n marker</numerusform>
            <numerusform>%n markers</numerusform>
        </translation>
    </message>
    <message>
        <source>(none)</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>The demo workstation could not be loaded: %1</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::MapsPage</name>
    <message>
        <source>Marker-to-object maps — coming with the mapping wizard</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Here you will build the map between the 3D markers around a workpiece and the workpiece itself: the robot looks at the part from several views, Waymark projects the CAD contours into the live images, and you accept or reject each view. The page will list the stored maps of each workstation with their spread (mm, degrees) and every observation, accepted or rejected, with the reason.</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::SettingsDialog</name>
    <message>
        <source>Settings</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Hardware</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Simulated demo workstation</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Real cameras and robot</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Real hardware is not implemented yet: Waymark keeps running on the simulated demo workstation until the camera and robot drivers are available.</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Backend:</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Left camera (IPv4):</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Right camera (IPv4):</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Robot controller (IPv4):</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Storage</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Browse…</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Database file:</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Display</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Millimetres (mm)</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Metres (m)</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Degrees (°)</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Radians (rad)</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Language:</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Lengths:</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Angles:</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>A new language takes effect when Waymark is restarted.</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Left camera: "%1" is not an IPv4 address (expected e.g. 192.168.10.11).</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Right camera: "%1" is not an IPv4 address (expected e.g. 192.168.10.12).</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Left and right camera have the same address; each needs its own.</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Robot controller: "%1" is not an IPv4 address (expected e.g. 192.168.10.2).</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Database file: "%1" is a directory; enter a file name such as waymark.sqlite.</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Database file</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>SQLite databases (*.sqlite *.db);;All files (*)</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::StereoCalibrationPage</name>
    <message>
        <source>Stereo calibration — coming with the calibration wizard</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>This page will guide you through capturing views of the calibration plate with both cameras: where to hold the plate next, which views were accepted or rejected and why, and finally the reprojection error (px) and the baseline (mm) with a plain verdict whether the calibration is good enough. Until then it shows the live camera pair.</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::StereoCameraView</name>
    <message>
        <source>Left camera</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Right camera</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>left</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>right</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>%1 (%2, %3) grey %4</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>No images yet</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>%1 × %2 px</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>%1 fps</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>pair %1</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>camera error: %1</source>
        <translation type="unfinished" />
    </message>
</context>
<context>
    <name>waymark::widgets::WorkstationsPage</name>
    <message>
        <source>Workstations</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Coming with the store</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Adding workstations, editing their CAD part and marker layout, and choosing which one the robot is docked at will appear here once workstations are stored in the database.</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Reset view</source>
        <translation type="unfinished" />
    </message>
    <message>
        <source>Drag to orbit, Shift+drag or middle button to pan, wheel or right button to zoom.</source>
        <translation type="unfinished" />
    </message>
</context>
</TS>
