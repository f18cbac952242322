# Sentence templates. Slots: {target} (the object to move), {rel} (a relation phrase), {refs} (one to
# three reference objects, joined with "and" and commas). Each object gets its own determiner (the, a,
# my, that, or none) and optional modifiers. `train` and `dev` share no template, so a dev score measures
# generalisation to new sentence frames.
train:
  # imperative
  - put {target} {rel} {refs}
  - place {target} {rel} {refs}
  - move {target} {rel} {refs}
  - set {target} {rel} {refs}
  - set {target} down {rel} {refs}
  - put {target} down {rel} {refs}
  - bring {target} {rel} {refs}
  - position {target} {rel} {refs}
  - drop {target} {rel} {refs}
  - lay {target} {rel} {refs}
  - stand {target} {rel} {refs}
  - slide {target} {rel} {refs}
  - shift {target} {rel} {refs}
  - relocate {target} {rel} {refs}
  - pick up {target} and put it {rel} {refs}
  - take {target} and put it {rel} {refs}
  - grab {target} and place it {rel} {refs}
  - get {target} and move it {rel} {refs}
  - take {target}, then set it {rel} {refs}
  - "{rel} {refs}, put {target}"
  - "{rel} {refs}, place {target}"
  - put {target} right there {rel} {refs}
  - move {target} over {rel} {refs}
  - place {target} so that it is {rel} {refs}
  # polite
  - please put {target} {rel} {refs}
  - put {target} {rel} {refs}, please
  - could you put {target} {rel} {refs}
  - can you place {target} {rel} {refs}
  - would you move {target} {rel} {refs}
  - could you please set {target} {rel} {refs}
  - would you mind putting {target} {rel} {refs}
  - kindly place {target} {rel} {refs}
  - can you please move {target} {rel} {refs}
  - please, could you take {target} and put it {rel} {refs}
  - will you put {target} {rel} {refs}
  # indirect
  - I'd like {target} {rel} {refs}
  - I would like you to put {target} {rel} {refs}
  - I want {target} {rel} {refs}
  - I need {target} {rel} {refs}
  - I want you to move {target} {rel} {refs}
  - it would be great if you could put {target} {rel} {refs}
  - I'd like you to place {target} {rel} {refs}
  - make sure {target} is {rel} {refs}
  - I'd like the robot to put {target} {rel} {refs}
  # declarative
  - "{target} should go {rel} {refs}"
  - "{target} should be {rel} {refs}"
  - "{target} belongs {rel} {refs}"
  - "{target} needs to be {rel} {refs}"
  - "{target} goes {rel} {refs}"
  - "{target} has to go {rel} {refs}"
  - "{target} must be placed {rel} {refs}"
  - the right place for {target} is {rel} {refs}
  - "{target} could go {rel} {refs}"
  - "{target} is supposed to be {rel} {refs}"
  - "{target}: {rel} {refs}"
  # more verbs and frames
  - stick {target} {rel} {refs}
  - pop {target} {rel} {refs}
  - tuck {target} {rel} {refs}
  - park {target} {rel} {refs}
  - keep {target} {rel} {refs}
  - arrange {target} {rel} {refs}
  - rest {target} {rel} {refs}
  - push {target} {rel} {refs}
  - carry {target} {rel} {refs}
  - transfer {target} {rel} {refs}
  - hand me {target} and then put it {rel} {refs}
  - first take {target}, then place it {rel} {refs}
  - find {target} and move it {rel} {refs}
  - lift {target} and set it {rel} {refs}
  - pick {target} up and put it {rel} {refs}
  - put {target} back {rel} {refs}
  - move {target} a little {rel} {refs}
  - now place {target} somewhere {rel} {refs}
  - just put {target} {rel} {refs}
  - quickly move {target} {rel} {refs}
  - carefully place {target} {rel} {refs}
  - could {target} be moved {rel} {refs}
  - is it possible to put {target} {rel} {refs}
  - do you mind moving {target} {rel} {refs}
  - would it be possible to place {target} {rel} {refs}
  - I'd appreciate it if you put {target} {rel} {refs}
  - I guess {target} could go {rel} {refs}
  - maybe move {target} {rel} {refs}
  - what about putting {target} {rel} {refs}
  - how about {target} {rel} {refs}
  - we need {target} {rel} {refs}
  - the robot should place {target} {rel} {refs}
  - your task is to put {target} {rel} {refs}
  - time to move {target} {rel} {refs}
  - get {target} {rel} {refs}
  - have {target} {rel} {refs}
  - I want to see {target} {rel} {refs}
  - put {target}, {rel} {refs}
  - place {target} down {rel} {refs} for me
fillers:  # said around a command; they carry no entity, though some name things that are not objects here
  before: ["okay, ", "ok ", "alright, ", "so ", "um, ", "right, ", "well, ", "oh, and ", "next, ",
           "after lunch, ", "when you have a minute, ", "for the party, ", "while I cook, "]
  after: [" please", " thanks", ", thank you", " for me", " when you can", " right away", " quickly", ", okay",
          ", it keeps rolling away", " before the guests arrive", ", the table looks messy", ", my hands are full",
          " so the cat leaves it alone", ", it looks nicer there", " like yesterday", " for the photo shoot"]
dev:
  - go ahead and put {target} {rel} {refs}
  - now move {target} {rel} {refs}
  - let's put {target} {rel} {refs}
  - I'd prefer {target} {rel} {refs}
  - would you be so kind as to place {target} {rel} {refs}
  - "{target} would look better {rel} {refs}"
  - try putting {target} {rel} {refs}
  - hey robot, set {target} {rel} {refs}
  - please take {target} and set it down {rel} {refs}
  - you should put {target} {rel} {refs}
  - can {target} go {rel} {refs}
  - I think {target} ought to be {rel} {refs}
  - store {target} {rel} {refs}
  - leave {target} {rel} {refs}
