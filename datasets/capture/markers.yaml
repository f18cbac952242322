# An example marker catalog for the YCB/KIT-like objects of the shipped scenes. Copy it, keep the objects
# you have, measure them, and print the sheet: `sceneman markers print markers.yaml -o sheet.png`.
#
# Marker frames follow OpenCV: x right and y up in the printed marker, z out of its face; `size` is the
# black square's side in metres (measure it on the print). Each object's marker is stuck on its top face,
# its top edge pointing along the object's +y; `offset` (default: the centre of the top face) is where the
# object's centre is in the marker's frame.
dictionary: DICT_4X4_50
# 16 cm with its white border fits on A4; larger is better (a 20 cm marker tilts ~0.2 deg, a 10 cm ~1.2)
world: {marker: 0, size: 0.16}
objects:
  - {marker: 1, size: 0.05, id: apple_tea, name: apple tea, geometry: {type: box, size: [0.07, 0.065, 0.125]}}
  - {marker: 2, size: 0.05, id: mint_tea, name: mint tea, geometry: {type: box, size: [0.07, 0.065, 0.125]}}
  - {marker: 3, size: 0.05, id: orange_juice, name: orange juice, geometry: {type: box, size: [0.07, 0.07, 0.2]}}
  - {marker: 4, size: 0.05, id: milk, name: milk, geometry: {type: box, size: [0.07, 0.07, 0.195]}}
  - {marker: 5, size: 0.04, id: tomato_soup, name: tomato soup can,
     geometry: {type: cylinder, radius: 0.033, height: 0.1}}
  - {marker: 6, size: 0.06, id: coffee_can, name: coffee can, geometry: {type: cylinder, radius: 0.051, height: 0.14}}
  # marker at the left end of the top (the rusk's centre is 5 cm right of it and 5 cm down), so that what
  # stands on the rusk does not hide it
  - {marker: 7, size: 0.04, id: rusk, name: rusk, offset: [0.05, 0.0, -0.05],
     geometry: {type: box, size: [0.16, 0.065, 0.1]}}
  - {marker: 8, size: 0.05, id: sponge, name: sponge, geometry: {type: box, size: [0.11, 0.07, 0.04]}}
  - {marker: 9, size: 0.05, id: tuna_can, name: tuna fish can, geometry: {type: cylinder, radius: 0.043, height: 0.033}}
  # a mesh (relative to this file): its marker sits on the rim, 10 cm above the bottom
  - {marker: 10, size: 0.045, id: mug, name: mug, geometry: {type: mesh, path: ../meshes/mug.obj}}
furniture:
  # the world marker lies 20 cm in front of the table's centre: the table top is the plane z = 0
  - {id: table, name: table, position: [0.0, 0.2, -0.02], geometry: {type: box, size: [1.2, 0.8, 0.04]},
     movable: false}
