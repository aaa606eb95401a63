#!/usr/bin/env bash
# The project's test command: set-up (idempotent), the linter, then every test of the
# workspace with pytest (unit tests of the pure cores and the tests that start nodes in
# separate processes and talk over DDS). Extra arguments go to pytest, e.g.
#     scripts/test.sh -k plant -x
# Exits non-zero on any failure, including "no tests collected".
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup.sh
# shellcheck source=scripts/env.sh
source scripts/env.sh

echo "test: ruff check"
ruff check .

echo "test: pytest"
set +e
python -m pytest -q -ra "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "test: pytest collected no tests; that is a failure" >&2
  exit 1
fi
exit "$rc"
