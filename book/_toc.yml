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
      - file: chapters/02_rigid_motions
  - caption: Back matter
    chapters:
      - file: book/bibliography
