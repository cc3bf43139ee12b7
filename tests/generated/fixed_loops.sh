#!/bin/sh
# fixed_loops.sh: fail if generated C has a loop whose trip count can depend on
# data. Allowed: for (v = START; v CMP LITERAL; v++ or v--), where START may
# be another loop's variable (nested loops over constant bounds). Refused:
# while, do, goto, break, continue, and any other for-header.
# usage: fixed_loops.sh FILE.c
awk '
    /(^|[^A-Za-z0-9_])(while|do|goto|break|continue)([^A-Za-z0-9_]|$)/ && !/^ *(\/\*|\*)/ {
        print FILENAME ":" FNR ": data-dependent control flow: " $0; bad = 1
    }
    /(^|[^A-Za-z0-9_])for *\(/ {
        if ($0 !~ /for \(([a-z]+) = [^;]*; [a-z]+ (<|<=|>|>=) -?[0-9]+( - 1)?; [a-z]+(\+\+|--)\)/) {
            print FILENAME ":" FNR ": loop bound is not a literal: " $0; bad = 1
        }
    }
    END { exit bad }
' "$1"
