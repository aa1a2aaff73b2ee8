<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="de_DE">
<context>
    <name>waymark::gui::MainWindow</name>
    <message>
        <source>Waymark %1</source>
        <translation>Waymark %1</translation>
    </message>
    <message>
        <source>Cameras: simulated · Robot: simulated</source>
        <translation>Kameras: simuliert · Roboter: simuliert</translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation>&amp;Datei</translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation>&amp;Beenden</translation>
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
        <source>Simulated demo workstation: %1

%2</source>
        <translation>Simulierter Demo-Arbeitsplatz: %1

%2</translation>
    </message>
    <message>
        <source>The demo workstation could not be loaded: %1</source>
        <translation>Der Demo-Arbeitsplatz konnte nicht geladen werden: %1</translation>
    </message>
</context>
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
</TS>
