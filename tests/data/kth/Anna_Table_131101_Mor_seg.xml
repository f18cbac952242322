<?xml version="1.0" encoding="utf-8"?>
<scenario>
   <type>Table</type>
   <dimensions><length>1.6</length><width>0.8</width></dimensions>
   <allObjects>
      <numberOfObjects>6</numberOfObjects>
      <object>
         <name>Monitor</name>
         <pose><x>0.55</x><y>0.55</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>0.5</length><width>0.2</width><height>0.4</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Keyboard</name>
         <pose><x>0.6</x><y>0.15</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>0.45</length><width>0.15</width><height>0.03</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>mouse1</name>
         <pose><x>1.15</x><y>0.15</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>0.06</length><width>0.1</width><height>0.04</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Mug_1</name>
         <pose><x>0.1</x><y>0.2</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>1.5707963267948966</yaw></pose>
         <dimensions><length>0.4</length><width>0.2</width><height>0.1</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Papers_2</name>
         <pose><x>0.2</x><y>0.3</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>-1.459645e+37</length><width>4.584768e-41</width><height>0.086</height></dimensions>
         <indices count="10"/>
      </object>
      <object>
         <name>Mouse</name>
         <pose><x>1.0</x><y>0.1</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>0</yaw></pose>
         <dimensions><length>0.09</length><width>0.135</width><height>4.600571e+35</height></dimensions>
         <indices count="10"/>
      </object>
   </allObjects>
</scenario>
