<?xml version="1.0"?>
<scenario>
   <allObjects>
      <object>
         <name>Mug</name>
