# Table of contents of heli-book. Paths are relative to the repository root.
format: jb-book
root: book/intro
parts:
  - caption: Front matter
    chapters:
      - file: book/notation
  - caption: Back matter
    chapters:
      - file: book/bibliography
