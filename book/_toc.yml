# Table of contents of heli-book. Paths are relative to the repository root.
# Each chapter has its exercise page (chapters/exercises/exNN_*.md) as a section.
format: jb-book
root: book/intro
parts:
  - caption: Front matter
    chapters:
      - file: book/notation
  - caption: Modeling the helicopter
    numbered: true
    chapters:
      - file: chapters/01_rig
        sections:
          - file: chapters/exercises/ex01_rig
      - file: chapters/02_rigid_motions
        sections:
          - file: chapters/exercises/ex02_rigid_motions
      - file: chapters/03_kinematics
        sections:
          - file: chapters/exercises/ex03_kinematics
      - file: chapters/04_dynamics
        sections:
          - file: chapters/exercises/ex04_dynamics
      - file: chapters/05_simulation
        sections:
          - file: chapters/exercises/ex05_simulation
  - caption: Flatness-based control
    numbered: true
    chapters:
      - file: chapters/06_geometry
        sections:
          - file: chapters/exercises/ex06_geometry
      - file: chapters/07_non_flatness
        sections:
          - file: chapters/exercises/ex07_non_flatness
      - file: chapters/08_flat_modification
        sections:
          - file: chapters/exercises/ex08_flat_modification
      - file: chapters/09_trajectories
        sections:
          - file: chapters/exercises/ex09_trajectories
      - file: chapters/10_controller
        sections:
          - file: chapters/exercises/ex10_controller
  - caption: In the laboratory
    numbered: true
    chapters:
      - file: chapters/11_lab_rig
        sections:
          - file: chapters/exercises/ex11_lab_rig
      - file: chapters/12_identify
        sections:
          - file: chapters/exercises/ex12_identify
  - caption: Beyond the paper
    numbered: true
    chapters:
      - file: chapters/13_lqr_observer
        sections:
          - file: chapters/exercises/ex13_lqr_observer
  - caption: API reference
    chapters:
      - file: book/api/index
        sections:
          - file: book/api/heli_lib
          - file: book/api/params
          - file: book/api/symbolic
          - file: book/api/generated
          - file: book/api/flatness
          - file: book/api/control
          - file: book/api/sim
          - file: book/api/fast
          - file: book/api/rig
          - file: book/api/identify
          - file: book/api/exercises
          - file: book/api/cli
  - caption: Back matter
    chapters:
      - file: book/paper_map
      - file: book/bibliography
