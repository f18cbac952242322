<?xml version="1.0" encoding="utf-8"?>
<scenario>
   <type>Table</type>
   <dimensions><length>1.6</length><width>0.8</width></dimensions>
   <allObjects>
      <numberOfObjects>4</numberOfObjects>
      <object>
         <name>Monitor</name>
         <pose><x>0.5</x><y>0.5</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0.1</yaw></pose>
         <dimensions><length>0.5</length><width>0.2</width><height>0.4</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Keyboard</name>
         <pose><x>0.55</x><y>0.1</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>6.2</yaw></pose>
         <dimensions><length>0.45</length><width>0.15</width><height>0.03</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Mouse</name>
         <pose><x>1.1</x><y>0.12</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>0.06</length><width>0.1</width><height>0.04</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>PenStand</name>
         <pose><x>1.58</x><y>0.368</y><z>-0.02</z><roll>0</roll><pitch>0</pitch><yaw>6.073746</yaw></pose>
         <dimensions><length>-0.9202085</length><width>0.08</width><height>0.19</height></dimensions>
         <indices count="10"/>
      </object>
   </allObjects>
</scenario>
