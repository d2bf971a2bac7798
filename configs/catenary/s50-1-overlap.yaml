# The seed case's line (configs/catenary/s50-1.yaml, Lee & Park's s50-1) as two tension sections
# joined by a three-span overlap: what the pantograph meets at every junction of tension sections.
# Both sections are the s50-1 catenary (its wires, droppers, steady arms: nothing changed) on 50 m
# spans; the line runs 0 - 650 m (the seed case's 13 spans), the overlap's three spans are
# 350 - 500 m (the line's spans 8 - 10), the seed case's window 400 - 500 m lies inside it.
#
# Geometry (NOT from the paper, which models one section: each a plain engineering choice, in the
# range EN 50119 designs use):
#   - section A: anchor at 0 m, in running (working height) to the support at 400 m; raised
#     0.12 m at 450 m and 0.40 m at 500 m (the last support it passes, "100 - 500 mm" in the
#     design notes); its anchor span 500 - 550 m rises to the anchor at 0.80 m;
#   - section B mirrors it: anchor at 300 m (0.80 m), raised 0.40 m at 350 m and 0.12 m at
#     400 m, in running from 450 m to its anchor at 650 m;
#   - in the overlap's middle span (400 - 450 m) each wire is held at its droppers (5, 15, 25,
#     35, 45 m from the support): A at 0, 0, 0, 20, 80 mm and B at 80, 20, 0, 0, 0 mm (a parabola
#     h = 0.2 mm/m^2 (x - 25 m)^2 from mid-span on: gentle enough that every dropper stays in
#     tension), so both wires are at working height around mid-span (425 m) and the head
#     touches both there;
#   - the anchor spans carry droppers like any span; the anchors hold the wires' heights
#     (messenger anchored at its system height above the contact wire's anchor);
#   - stagger: +/- 0.2 m for both wires (geometry only in this 2-D model; in the line the two
#     wires run about 0.2 m apart laterally through the overlap).
# Mirror-symmetric about 425 m: tests/validation/test_overlaps.py uses that.
name: s50-1 two tension sections, three-span overlap
sections:
  - name: A
    start_m: 0.0
    catenary:
      base: s50-1
      name: s50-1 section A
      n_spans: null          # the base's uniform form, replaced by the span list
      span_length_m: null
      spans:
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0, dropper_heights_m: [0.0, 0.0, 0.0, 0.02, 0.08]}
        - {length_m: 50.0, support_height_m: 0.12}
        - {length_m: 50.0, support_height_m: 0.40}
      last_anchor_height_m: 0.80
  - name: B
    start_m: 300.0
    catenary:
      base: s50-1
      name: s50-1 section B
      n_spans: null
      span_length_m: null
      spans:
        - {length_m: 50.0, support_height_m: 0.80}
        - {length_m: 50.0, support_height_m: 0.40}
        - {length_m: 50.0, support_height_m: 0.12, dropper_heights_m: [0.08, 0.02, 0.0, 0.0, 0.0]}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
        - {length_m: 50.0}
