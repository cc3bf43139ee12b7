#!/bin/sh
# fixed_loops.sh: fail if generated C has a loop whose trip count can depend on
# data. Allowed: for (v = START; v CMP LITERAL; v++ or v--), the same v in all
# three parts, where START may be another loop's variable (nested loops over
# constant bounds). Refused: while, do, goto, break, continue, a return inside
# a loop's body, and any other for-header.
# usage: fixed_loops.sh FILE.c
awk '
    {
        code = $0
        gsub(/\/\*[^*]*\*+([^\/*][^*]*\*+)*\//, "", code)   # comments on the line
        gsub(/"[^"]*"/, "\"\"", code)                        # and strings
    }
    code ~ /(^|[^A-Za-z0-9_])(while|do|goto|break|continue)([^A-Za-z0-9_]|$)/ && code !~ /^ *\*/ {
        print FILENAME ":" FNR ": data-dependent control flow: " $0; bad = 1
    }
    code ~ /(^|[^A-Za-z0-9_])return([^A-Za-z0-9_]|$)/ && (nloops > 0 || body_next) {
        print FILENAME ":" FNR ": return inside a loop: " $0; bad = 1
    }
    { body_next = 0 }
    code ~ /(^|[^A-Za-z0-9_])for *\(/ {
        if (code !~ /for \(([a-z]+) = [^;]*; [a-z]+ (<|<=|>|>=) -?[0-9]+( - 1)?; [a-z]+(\+\+|--)\)/) {
            print FILENAME ":" FNR ": loop bound is not a literal: " $0; bad = 1
        } else {
            h = code; sub(/.*for \(/, "", h)
            v1 = h; sub(/ .*/, "", v1)
            v2 = h; sub(/^[^;]*; /, "", v2); sub(/ .*/, "", v2)
            v3 = h; sub(/^[^;]*;[^;]*; /, "", v3); sub(/(\+\+|--)\).*/, "", v3)
            if (v1 != v2 || v1 != v3) {
                print FILENAME ":" FNR ": loop tests or steps another variable: " $0; bad = 1
            }
        }
        if (code ~ /\{ *$/)
            loopdepth[++nloops] = depth        # body in braces: until depth is back
        else
            body_next = 1                      # a one-statement body on the next line
    }
    {
        n = gsub(/\{/, "{", code); m = gsub(/\}/, "}", code)
        depth += n - m
        while (nloops > 0 && depth <= loopdepth[nloops])
            nloops--
    }
    END { exit bad }
' "$1"
