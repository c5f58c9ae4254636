#!/usr/bin/env python3
"""Checks Spinner's layering against its CMake targets.

  check_layering.py SOURCE_DIR LAYERING_FILE

LAYERING_FILE (written by cmake/SpinnerInstall.cmake) has one line per library: its target, its
folder and the libraries it links. Fails (exit 1, one line per violation) if
  - a library's file includes anything from examples/ or tests/ (examples/support excepted:
    it is the studies' own library), or
  - a library's file includes a header of another library's folder without linking that
    library directly (a header it uses is a declared dependency).
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def main(source_dir, layering_file):
    folder_of, links_of = {}, {}
    for line in open(layering_file):
        parts = line.split()
        if len(parts) >= 2:
            folder_of[parts[0]] = parts[1]
            links_of[parts[0]] = set(parts[2:])
    # The deepest folder wins: diagrams/simulator belongs to spinner_simulator, not spinner_diagrams.
    by_folder = sorted(folder_of.items(), key=lambda kv: -len(kv[1]))

    def owner(path):  # the library whose folder holds `path` (relative to the source root)
        for target, folder in by_folder:
            if path == folder or path.startswith(folder + "/"):
                return target
        return None

    errors = []
    for target, folder in folder_of.items():
        root = os.path.join(source_dir, folder)
        for name in sorted(os.listdir(root)):
            if not name.endswith((".h", ".cc")):
                continue
            rel = f"{folder}/{name}"
            for inc in INCLUDE.findall(open(os.path.join(root, name)).read()):
                if inc.startswith("spinner/"):
                    inc = inc[len("spinner/"):]
                elif inc.startswith(("examples/", "tests/")) and target != "spinner_examples_support":
                    errors.append(f"{rel}: includes {inc} (a library may not include examples/ or tests/)")
                    continue
                used = owner(os.path.dirname(inc))
                if used is None or used == target:
                    continue
                if used not in links_of[target]:
                    errors.append(f"{rel}: includes {inc} of {used}, which {target} does not link")
    for e in errors:
        print(e)
    print(f"check_layering: {len(folder_of)} libraries, {len(errors)} violations")
    return 1 if errors else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: check_layering.py SOURCE_DIR LAYERING_FILE")
    sys.exit(main(sys.argv[1], sys.argv[2]))
