<?xml version="1.0" encoding="utf-8"?>
<scenario>
   <dimensions><length>1.6</length><width>0.8</width></dimensions>
   <allObjects>
      <numberOfObjects>1</numberOfObjects>
      <object>
         <name>Keyboard_1</name>
         <pose><x>1.06</x><y>0.187</y><z>0.0</z><roll>0</roll><pitch>0</pitch><yaw>6.248279</yaw></pose>
         <dimensions><length>-4.10823e-16</length><width>4.564169e-41</width><height>-3.525089e-16</height></dimensions>
         <indices count="10"/>
      </object>
   </allObjects>
</scenario>
