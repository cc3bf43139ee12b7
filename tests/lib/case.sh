# case.sh: the prologue of the test scripts that count their checks, sourced by each after it has
# read its own arguments and before any cd:   . "$(dirname "$0")/../lib/case.sh"
# It gives $tmp, a private directory removed when the script exits (spool-SCRIPT.XXXXXX); ok and
# bad, which print a check's outcome and count it; le A B, true when A is a number at most B (an
# empty or nan A is not); verdict, the script's last word; and run_case CASE, which runs the
# function case_CASE, then verdict. tests/lib/ has no CMakeLists.txt: it adds no test itself.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/spool-$(basename "$0" .sh).XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
pass=0
fail=0
ok() { echo "  PASS: $*"; pass=$((pass + 1)); }
bad() { echo "  FAIL: $*"; fail=$((fail + 1)); }
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a != "nan" && a + 0 <= b + 0) }'; }

# The verdict, the script's last command: "N passed, M failed"; status 0 only when no check
# failed and at least one passed (a case that checked nothing has not passed).
verdict() {
    echo "$pass passed, $fail failed"
    [ "$fail" -eq 0 ] && [ "$pass" -gt 0 ]
}

# run_case CASE: case_CASE, then verdict; exit 2 when the script has no such case.
run_case() {
    command -v "case_$1" >/dev/null 2>&1 || { echo "$(basename "$0"): no case '$1'" >&2; exit 2; }
    "case_$1"
    verdict
}
