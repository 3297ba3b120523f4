# A miniature of the paper's environment model: two adjacent viewpoints whose room categories are
# linked by a symmetric potential, an existence variable per object category and viewpoint caused by
# the room, and an imperfect observation of each existence. Numbers are illustrative.
format: chainsearch-model
version: 1
name: two-viewpoints
index:
  v: [1, 2]
  c: [mug, toothbrush]
  rooms: [kitchen, bathroom, bedroom]
tables:
  room_prior: [0.4, 0.3, 0.3]
  room_pair:
    - [0.30, 0.02, 0.03]
    - [0.02, 0.25, 0.03]
    - [0.03, 0.03, 0.29]
  E|V[mug]:            # P(E = no/yes | room)
    - [0.40, 0.60]
    - [0.95, 0.05]
    - [0.90, 0.10]
  E|V[toothbrush]:
    - [0.98, 0.02]
    - [0.30, 0.70]
    - [0.97, 0.03]
  detection:           # P(O | E): 1% false positives, 5% false negatives
    - [0.99, 0.01]
    - [0.05, 0.95]
variables:
  - {name: "V{v}", for: {v: v}, states: "@rooms"}
  - {name: "E[{c},{v}]", for: {c: c, v: v}, states: ["no", "yes"]}
  - {name: "O[{c},{v}]", for: {c: c, v: v}, states: ["no", "yes"]}
potentials:
  - {variables: ["V1", "V2"], table: "@room_pair"}
cpds:
  - {child: "E[{c},{v}]", parents: ["V{v}"], for: {c: c, v: v}, table: "@E|V[{c}]"}
  - {child: "O[{c},{v}]", parents: ["E[{c},{v}]"], for: {c: c, v: v}, table: "@detection"}
