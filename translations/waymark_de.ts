<?xml version='1.0' encoding='utf-8'?>
<!DOCTYPE TS>
<TS version="2.1" language="de_DE">
<context>
    <name>waymark::widgets::AboutDialog</name>
    <message>
        <source>About Waymark</source>
        <translation>Über Waymark</translation>
    </message>
    <message>
        <source>&lt;h3&gt;Waymark %1&lt;/h3&gt;&lt;p&gt;Teach-free setup and precise pick/place for mobile manipulators.&lt;/p&gt;</source>
        <translation>&lt;h3&gt;Waymark %1&lt;/h3&gt;&lt;p&gt;Einrichtung ohne Teachen und präzises Greifen und Ablegen für mobile Manipulatoren.&lt;/p&gt;</translation>
    </message>
    <message>
        <source>Built with:</source>
        <translation>Erstellt mit:</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::CalibrationPage</name>
    <message>
        <source>Stereo pair</source>
        <translation>Stereokamerapaar</translation>
    </message>
    <message>
        <source>Hand-eye</source>
        <translation>Hand-Auge</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::HandEyeCalibrationPage</name>
    <message>
        <source>Hand-eye calibration — coming with the calibration wizard</source>
        <translation>Hand-Auge-Kalibrierung – folgt mit dem Kalibrierassistenten</translation>
    </message>
    <message>
        <source>This page will move the robot through a set of poses around the calibration plate, capture the plate in each, and compute where the camera sits on the flange (flange_from_camera). It will show the residuals per pose in mm and degrees, the poses it rejected and why, and the history of earlier hand-eye calibrations.</source>
        <translation>Diese Seite wird den Roboter durch eine Reihe von Posen rund um die Kalibrierplatte fahren, die Platte in jeder Pose aufnehmen und berechnen, wo die Kamera am Flansch sitzt (flange_from_camera). Sie wird die Restfehler je Pose in mm und Grad zeigen, die verworfenen Posen mit Begründung und den Verlauf früherer Hand-Auge-Kalibrierungen.</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::HistoryPage</name>
    <message>
        <source>History — coming with the database</source>
        <translation>Verlauf – folgt mit der Datenbank</translation>
    </message>
    <message>
        <source>Here reviewers will browse every stereo and hand-eye calibration with its metrics, every map with its observations, and the log of every job with its support points, filtered by workstation and date.</source>
        <translation>Hier werden Prüfer jede Stereo- und Hand-Auge-Kalibrierung mit ihren Kennzahlen durchsehen, jede Karte mit ihren Beobachtungen und das Protokoll jedes Auftrags mit seinen Stützpunkten, gefiltert nach Arbeitsplatz und Datum.</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::ImageView</name>
    <message>
        <source>Waiting for images…</source>
        <translation>Warte auf Bilder …</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::JobsPage</name>
    <message>
        <source>Pick/place jobs — coming with the servoing jobs</source>
        <translation>Greif- und Ablegeaufträge – folgen mit den Servoing-Aufträgen</translation>
    </message>
    <message>
        <source>Here the operator will start a pick/place job between two workstations, follow each support point and the final grip in the live images and in the 3D view, and stop the robot at any time. Until then the page shows the live camera pair and the cell.</source>
        <translation>Hier wird der Bediener einen Greif- und Ablegeauftrag zwischen zwei Arbeitsplätzen starten, jeden Stützpunkt und den abschließenden Griff in den Livebildern und in der 3D-Ansicht verfolgen und den Roboter jederzeit anhalten. Bis dahin zeigt die Seite das Live-Kamerapaar und die Zelle.</translation>
    </message>
</context>
<context>
    <name>waymark::gui::MainWindow</name>
    <message>
        <source>Waymark %1</source>
        <translation>Waymark %1</translation>
    </message>
    <message>
        <source>Workstations</source>
        <translation>Arbeitsplätze</translation>
    </message>
    <message>
        <source>Calibration</source>
        <translation>Kalibrierung</translation>
    </message>
    <message>
        <source>Maps</source>
        <translation>Karten</translation>
    </message>
    <message>
        <source>Jobs</source>
        <translation>Aufträge</translation>
    </message>
    <message>
        <source>History</source>
        <translation>Verlauf</translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation>&amp;Datei</translation>
    </message>
    <message>
        <source>&amp;Settings…</source>
        <translation>&amp;Einstellungen …</translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation>&amp;Beenden</translation>
    </message>
    <message>
        <source>&amp;Go</source>
        <translation>&amp;Gehe zu</translation>
    </message>
    <message>
        <source>&amp;Workstations</source>
        <translation>&amp;Arbeitsplätze</translation>
    </message>
    <message>
        <source>&amp;Calibration</source>
        <translation>&amp;Kalibrierung</translation>
    </message>
    <message>
        <source>&amp;Maps</source>
        <translation>Kar&amp;ten</translation>
    </message>
    <message>
        <source>&amp;Jobs</source>
        <translation>A&amp;ufträge</translation>
    </message>
    <message>
        <source>&amp;History</source>
        <translation>&amp;Verlauf</translation>
    </message>
    <message>
        <source>&amp;Help</source>
        <translation>&amp;Hilfe</translation>
    </message>
    <message>
        <source>&amp;About Waymark</source>
        <translation>Ü&amp;ber Waymark</translation>
    </message>
    <message>
        <source>streaming</source>
        <translation>Bildstrom läuft</translation>
    </message>
    <message>
        <source>open</source>
        <translation>geöffnet</translation>
    </message>
    <message>
        <source>closed</source>
        <translation>geschlossen</translation>
    </message>
    <message>
        <source>error: %1</source>
        <translation>Fehler: %1</translation>
    </message>
    <message>
        <source>Cameras: real pair selected (%1, %2) but not implemented yet — simulated (%3), %4</source>
        <translation>Kameras: echtes Paar gewählt (%1, %2), aber noch nicht umgesetzt – simuliert (%3), %4</translation>
    </message>
    <message>
        <source>Cameras: simulated (%1), %2</source>
        <translation>Kameras: simuliert (%1), %2</translation>
    </message>
    <message>
        <source>Robot: real robot selected (%1) but not implemented yet — simulated, not connected</source>
        <translation>Roboter: echter Roboter gewählt (%1), aber noch nicht umgesetzt – simuliert, nicht verbunden</translation>
    </message>
    <message>
        <source>Robot: simulated (nominal UR10 kinematics), not connected</source>
        <translation>Roboter: simuliert (nominelle UR10-Kinematik), nicht verbunden</translation>
    </message>
    <message>
        <source>Database: %1</source>
        <translation>Datenbank: %1</translation>
    </message>
    <message>
        <source>Simulated demo workstation: %1

%2</source>
        <translation>Simulierter Demo-Arbeitsplatz: %1

%2</translation>
    </message>
    <message>
        <source>Part: %1 (%2 × %3 × %4 mm)</source>
        <translation>Werkstück: %1 (%2 × %3 × %4 mm)</translation>
    </message>
    <message numerus="yes">
        <source>%n marker(s)</source>
        <translation>
            <numerusform>%n Marker</numerusform>
            <numerusform>%n Marker</numerusform>
        </translation>
    </message>
    <message>
        <source>(none)</source>
        <translation>(keiner)</translation>
    </message>
    <message>
        <source>The demo workstation could not be loaded: %1</source>
        <translation>Der Demo-Arbeitsplatz konnte nicht geladen werden: %1</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::MapsPage</name>
    <message>
        <source>Marker-to-object maps — coming with the mapping wizard</source>
        <translation>Marker-Objekt-Karten – folgen mit dem Kartenassistenten</translation>
    </message>
    <message>
        <source>Here you will build the map between the 3D markers around a workpiece and the workpiece itself: the robot looks at the part from several views, Waymark projects the CAD contours into the live images, and you accept or reject each view. The page will list the stored maps of each workstation with their spread (mm, degrees) and every observation, accepted or rejected, with the reason.</source>
        <translation>Hier erstellen Sie die Karte zwischen den 3D-Markern rund um ein Werkstück und dem Werkstück selbst: Der Roboter betrachtet das Werkstück aus mehreren Ansichten, Waymark projiziert die CAD-Konturen in die Livebilder, und Sie nehmen jede Ansicht an oder verwerfen sie. Die Seite wird die gespeicherten Karten jedes Arbeitsplatzes mit ihrer Streuung (mm, Grad) auflisten und jede Beobachtung, angenommen oder verworfen, mit Begründung.</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::SettingsDialog</name>
    <message>
        <source>Settings</source>
        <translation>Einstellungen</translation>
    </message>
    <message>
        <source>Hardware</source>
        <translation>Hardware</translation>
    </message>
    <message>
        <source>Simulated demo workstation</source>
        <translation>Simulierter Demo-Arbeitsplatz</translation>
    </message>
    <message>
        <source>Real cameras and robot</source>
        <translation>Echte Kameras und echter Roboter</translation>
    </message>
    <message>
        <source>Real hardware is not implemented yet: Waymark keeps running on the simulated demo workstation until the camera and robot drivers are available.</source>
        <translation>Echte Hardware ist noch nicht umgesetzt: Waymark läuft weiter auf dem simulierten Demo-Arbeitsplatz, bis die Kamera- und Robotertreiber verfügbar sind.</translation>
    </message>
    <message>
        <source>Backend:</source>
        <translation>Quelle:</translation>
    </message>
    <message>
        <source>Left camera (IPv4):</source>
        <translation>Linke Kamera (IPv4):</translation>
    </message>
    <message>
        <source>Right camera (IPv4):</source>
        <translation>Rechte Kamera (IPv4):</translation>
    </message>
    <message>
        <source>Robot controller (IPv4):</source>
        <translation>Robotersteuerung (IPv4):</translation>
    </message>
    <message>
        <source>Storage</source>
        <translation>Speicherung</translation>
    </message>
    <message>
        <source>Browse…</source>
        <translation>Durchsuchen …</translation>
    </message>
    <message>
        <source>Database file:</source>
        <translation>Datenbankdatei:</translation>
    </message>
    <message>
        <source>Display</source>
        <translation>Anzeige</translation>
    </message>
    <message>
        <source>Millimetres (mm)</source>
        <translation>Millimeter (mm)</translation>
    </message>
    <message>
        <source>Metres (m)</source>
        <translation>Meter (m)</translation>
    </message>
    <message>
        <source>Degrees (°)</source>
        <translation>Grad (°)</translation>
    </message>
    <message>
        <source>Radians (rad)</source>
        <translation>Radiant (rad)</translation>
    </message>
    <message>
        <source>Language:</source>
        <translation>Sprache:</translation>
    </message>
    <message>
        <source>Lengths:</source>
        <translation>Längen:</translation>
    </message>
    <message>
        <source>Angles:</source>
        <translation>Winkel:</translation>
    </message>
    <message>
        <source>A new language takes effect when Waymark is restarted.</source>
        <translation>Eine neue Sprache wird nach einem Neustart von Waymark wirksam.</translation>
    </message>
    <message>
        <source>Left camera: "%1" is not an IPv4 address (expected e.g. 192.168.10.11).</source>
        <translation>Linke Kamera: „%1“ ist keine IPv4-Adresse (erwartet z. B. 192.168.10.11).</translation>
    </message>
    <message>
        <source>Right camera: "%1" is not an IPv4 address (expected e.g. 192.168.10.12).</source>
        <translation>Rechte Kamera: „%1“ ist keine IPv4-Adresse (erwartet z. B. 192.168.10.12).</translation>
    </message>
    <message>
        <source>Left and right camera have the same address; each needs its own.</source>
        <translation>Linke und rechte Kamera haben dieselbe Adresse; jede braucht ihre eigene.</translation>
    </message>
    <message>
        <source>Robot controller: "%1" is not an IPv4 address (expected e.g. 192.168.10.2).</source>
        <translation>Robotersteuerung: „%1“ ist keine IPv4-Adresse (erwartet z. B. 192.168.10.2).</translation>
    </message>
    <message>
        <source>Database file: "%1" is a directory; enter a file name such as waymark.sqlite.</source>
        <translation>Datenbankdatei: „%1“ ist ein Verzeichnis; geben Sie einen Dateinamen wie waymark.sqlite ein.</translation>
    </message>
    <message>
        <source>Database file</source>
        <translation>Datenbankdatei</translation>
    </message>
    <message>
        <source>SQLite databases (*.sqlite *.db);;All files (*)</source>
        <translation>SQLite-Datenbanken (*.sqlite *.db);;Alle Dateien (*)</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::StereoCalibrationPage</name>
    <message>
        <source>Stereo calibration — coming with the calibration wizard</source>
        <translation>Stereokalibrierung – folgt mit dem Kalibrierassistenten</translation>
    </message>
    <message>
        <source>This page will guide you through capturing views of the calibration plate with both cameras: where to hold the plate next, which views were accepted or rejected and why, and finally the reprojection error (px) and the baseline (mm) with a plain verdict whether the calibration is good enough. Until then it shows the live camera pair.</source>
        <translation>Diese Seite wird Sie durch die Aufnahme der Kalibrierplatte mit beiden Kameras führen: wohin Sie die Platte als Nächstes halten, welche Ansichten angenommen oder verworfen wurden und warum, und zum Schluss den Rückprojektionsfehler (px) und die Basislänge (mm) mit einer klaren Aussage, ob die Kalibrierung gut genug ist. Bis dahin zeigt sie das Live-Kamerapaar.</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::StereoCameraView</name>
    <message>
        <source>Left camera</source>
        <translation>Linke Kamera</translation>
    </message>
    <message>
        <source>Right camera</source>
        <translation>Rechte Kamera</translation>
    </message>
    <message>
        <source>left</source>
        <translation>links</translation>
    </message>
    <message>
        <source>right</source>
        <translation>rechts</translation>
    </message>
    <message>
        <source>%1 (%2, %3) grey %4</source>
        <translation>%1 (%2, %3) Grauwert %4</translation>
    </message>
    <message>
        <source>No images yet</source>
        <translation>Noch keine Bilder</translation>
    </message>
    <message>
        <source>%1 × %2 px</source>
        <translation>%1 × %2 px</translation>
    </message>
    <message>
        <source>%1 fps</source>
        <translation>%1 Bilder/s</translation>
    </message>
    <message>
        <source>pair %1</source>
        <translation>Paar %1</translation>
    </message>
    <message>
        <source>camera error: %1</source>
        <translation>Kamerafehler: %1</translation>
    </message>
</context>
<context>
    <name>waymark::widgets::WorkstationsPage</name>
    <message>
        <source>Workstations</source>
        <translation>Arbeitsplätze</translation>
    </message>
    <message>
        <source>Coming with the store</source>
        <translation>Folgt mit der Datenbank</translation>
    </message>
    <message>
        <source>Adding workstations, editing their CAD part and marker layout, and choosing which one the robot is docked at will appear here once workstations are stored in the database.</source>
        <translation>Arbeitsplätze anlegen, ihr CAD-Werkstück und ihre Markeranordnung bearbeiten und wählen, an welchem der Roboter angedockt ist – all das erscheint hier, sobald Arbeitsplätze in der Datenbank gespeichert werden.</translation>
    </message>
    <message>
        <source>Reset view</source>
        <translation>Ansicht zurücksetzen</translation>
    </message>
    <message>
        <source>Drag to orbit, Shift+drag or middle button to pan, wheel or right button to zoom.</source>
        <translation>Ziehen zum Drehen, Umschalt+Ziehen oder mittlere Taste zum Verschieben, Mausrad oder rechte Taste zum Zoomen.</translation>
    </message>
</context>
</TS>
