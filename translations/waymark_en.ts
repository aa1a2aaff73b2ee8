<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="en_US">
<context>
    <name>waymark::gui::MainWindow</name>
    <message>
        <source>Waymark %1</source>
        <translation type="unfinished"></translation>
    </message>
</context>
</TS>
