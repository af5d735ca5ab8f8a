#!/bin/sh
# The machine-path rule: no tracked text file outside third-party code records an absolute path of the
# machine that wrote it (a result's "data": "/home/.../data/x" instead of the path as given). Tools record
# paths as their user gave them; committed results say DATA, RUN or a path relative to the repository.
# Usage: check_machine_paths.sh REPO_ROOT. Prints each offending line; exit 1 if any.
set -eu
cd "$1"
pattern='"/(home|root|work|tmp|Users|mnt|srv|var/tmp)/[^"]*"'
found=$(git ls-files -z -- . ':!:**/node_modules/**' ':!:tests/layout/check_machine_paths.sh' |
  xargs -0 grep -I -n -E "$pattern" -- 2>/dev/null || true)
if [ -n "$found" ]; then
  echo "absolute machine paths in tracked files (record the path as given, or DATA / RUN):"
  echo "$found"
  exit 1
fi
echo "no absolute machine paths in tracked files"
