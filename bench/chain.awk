# chain.awk: the model of bench/scale.sh and tests/scale: a pressure source
# feeding n library orifices and volumes in series (n pressure states, each
# volume coupled to its two neighbours).
# usage: awk -v n=N -v lib=PATH/models/lib/hydraulics.spool -f chain.awk > FILE.spool
BEGIN {
    printf "import \"%s\";\nmodel Chain%d {\n    PressureSource supply(p = 10 bar);\n", lib, n
    for (i = 1; i <= n; i++)
        printf "    Orifice o%d(A = 0.4 mm2);\n    Volume v%d(V = 0.02 L);\n", i, i
    printf "    connect(supply.out, o1.a);\n"
    for (i = 1; i <= n; i++) {
        printf "    connect(o%d.b, v%d.a);\n", i, i
        if (i < n)
            printf "    connect(v%d.a, o%d.a);\n", i, i + 1
    }
    printf "    output p_end: Pa = v%d.p;\n}\n", n
}
