# How people say each relation. `sceneman gen-commands` draws relation phrases from here, and grounding
# matches a command's relation phrase against them (longest common substring, eq. 5 of the paper).
left:
  - to the left of
  - left of
  - on the left side of
  - on the left of
  - at the left of
  - to the left side of
  - left side of
right:
  - to the right of
  - right of
  - on the right side of
  - on the right of
  - at the right of
  - to the right side of
  - right side of
in_front:
  - in front of
  - in the front of
  - at the front of
  - on the front side of
  - before
behind:
  - behind
  - in back of
  - at the back of
  - on the back side of
  - back behind
on_top:
  - on top of
  - "on"  # quoted: YAML 1.1 reads a bare on as true
  - onto
  - on to
  - atop
  - upon
  - up on
  - on the top of
  - on the lid of
close_to:
  - next to
  - near
  - beside
  - close to
  - by
  - near to
  - alongside
  - right by
  - close by
  - right next to
  - near by
far_from:
  - far from
  - far away from
  - away from
  - a long way from
  - distant from
  - well away from
between:
  - between
  - in between
  - halfway between
  - in the space between
  - in the gap between
among:
  - among
  - amongst
  - amid
  - in the middle of
  - in the midst of
  - surrounded by
closer_to:
  - closer to
  - a bit closer to
  - nearer to
  - a little closer to
  - closer towards
  - more towards
  - nearer
further_from:
  - further from
  - farther from
  - further away from
  - farther away from
  - a bit further from
  - a little farther from
other_side:
  - on the other side of
  - on the opposite side of
  - to the other side of
  - to the opposite side of
  - across from
  - opposite
