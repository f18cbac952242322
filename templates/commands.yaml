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
  # people's own phrasings and word orders
  - "{rel} {refs} is where {target} goes"
  - "{rel} {refs} is the spot for {target}"
  - let's have {target} {rel} {refs}
  - I'd love {target} {rel} {refs}
  - can we get {target} {rel} {refs}
  - please make it so {target} sits {rel} {refs}
  - "{target} ought to sit {rel} {refs}"
  - "{target} would be better off {rel} {refs}"
  - "{target} looks wrong there, put it {rel} {refs}"
  - shove {target} {rel} {refs}
  - plonk {target} down {rel} {refs}
  - could you be a dear and put {target} {rel} {refs}
  - put {target} so it ends up {rel} {refs}
  - I reckon {target} belongs {rel} {refs}
  - we usually keep {target} {rel} {refs}
  - "{target} always lives {rel} {refs}"
  - find a spot for {target} {rel} {refs}
  - make room for {target} {rel} {refs}
  - it'd be nice to have {target} {rel} {refs}
  - hey, move {target} {rel} {refs}, would you
  - place {target} carefully {rel} {refs}
  - set {target} gently {rel} {refs}
  - put {target} somewhere {rel} {refs}
  - move {target} so that it sits {rel} {refs}
  - reposition {target} {rel} {refs}
  - rearrange {target} to be {rel} {refs}
  - I'd rather have {target} {rel} {refs}
  - take {target} over {rel} {refs}
  - bring {target} over here, {rel} {refs}
  - could you shift {target} so it is {rel} {refs}
  - there's room {rel} {refs} for {target}
  - "{target} goes {rel} {refs} from now on"
  - pick out {target} and leave it {rel} {refs}
  - "{target} has been moved, so bring it back {rel} {refs}"
  - hmm, {target} would fit nicely {rel} {refs}
  - once you're done, drop {target} off {rel} {refs}
  - if there's space, put {target} {rel} {refs}
  - "{rel} {refs} please, {target}"
fillers:  # said around a command; they carry no entity, though some name things that are not objects here
  before: ["okay, ", "ok ", "alright, ", "so ", "um, ", "right, ", "well, ", "oh, and ", "next, ",
           "after lunch, ", "when you have a minute, ", "for the party, ", "while I cook, ", "hey, ",
           "listen, ", "hmm, ", "excuse me, ", "sorry, ", "let's see, "]
  after: [" please", " thanks", ", thank you", " for me", " when you can", " right away", " quickly", ", okay",
          ", it keeps rolling away", " before the guests arrive", ", the table looks messy", ", my hands are full",
          " so the cat leaves it alone", ", it looks nicer there", " like yesterday", " for the photo shoot",
          " if you don't mind", " when you get a chance",
          ", there's more space there", ", I keep knocking it over", " before I forget"]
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
  - mind shifting {target} {rel} {refs}
  - "{target} should probably sit {rel} {refs}"
  - slot {target} in {rel} {refs}
  - "{rel} {refs}, that is the place for {target}"
