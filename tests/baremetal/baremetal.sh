#!/bin/sh
# baremetal.sh: one model's generated C, NAME_step included (spool compile --step 1ms), built for a
# Cortex-M7 with hardware double precision:
#   arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -std=c99
#                     -Wall -Wextra -Werror
# (newlib's math.h), then checked: no byte in .data or .bss (or COMMON), and every undefined symbol
# of NAME.o and NAME_spool.o linked together (ld -r) is a math.h function or one of memcpy, memset,
# memmove, memcmp, which GCC may call for struct copies and zeroing loops in any C code and
# requires of every freestanding environment (newlib provides them). The symbols are printed.
# usage: baremetal.sh SPOOL SRC_DIR MODEL.spool (relative to SRC_DIR); exit 77: no arm-none-eabi-gcc
set -u
spool=$1
src=$2
model=$3
for tool in arm-none-eabi-gcc arm-none-eabi-ld arm-none-eabi-nm arm-none-eabi-objdump; do
    command -v $tool >/dev/null 2>&1 || { echo "SKIP: $tool not installed (gcc-arm-none-eabi)"; exit 77; }
done
. "$(dirname "$0")/../lib/case.sh"
flags="-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -std=c99 -Wall -Wextra -Werror"
# the functions of C99's <math.h> for double (the generated code uses double only)
mathfns=" acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp ldexp log
 log10 log1p log2 logb ilogb modf scalbn scalbln cbrt fabs hypot pow sqrt erf erfc lgamma tgamma ceil floor
 nearbyint rint lrint llrint round lround llround trunc fmod remainder remquo copysign nan nextafter
 nexttoward fdim fmax fmin fma "
mathfns=$(echo "$mathfns" | tr '\n' ' ')          # one blank between names, also at the line ends
support=" memcpy memset memmove memcmp "

finish() {
    verdict
    exit $?
}

"$spool" compile "$src/$model" --step 1ms --no-verify -o "$tmp/out" >"$tmp/compile.log" 2>&1 ||
    { cat "$tmp/compile.log"; bad "spool compile --step 1ms failed"; finish; }
name=$(cd "$tmp/out" && ls *_spool.c | sed 's/_spool\.c$//')
grep -q "^void ${name}_step(\|^int ${name}_step(" "$tmp/out/$name.c" || { bad "no ${name}_step in $name.c"; finish; }
for c in "$name.c" "${name}_spool.c"; do
    arm-none-eabi-gcc $flags -I "$tmp/out" -I "$src/runtime" -c "$tmp/out/$c" -o "$tmp/${c%.c}.o" 2>"$tmp/cc.log" &&
        ok "$c builds for cortex-m7 with -Werror" || { cat "$tmp/cc.log"; bad "$c does not build"; finish; }
done
arm-none-eabi-ld -r "$tmp/$name.o" "$tmp/${name}_spool.o" -o "$tmp/all.o" || { bad "ld -r failed"; finish; }
arm-none-eabi-nm "$tmp/all.o" | grep -q " T ${name}_step$" && ok "${name}_step is in the object" ||
    bad "${name}_step is not defined in the object"
# .data and .bss (and their -fdata-sections forms) must be empty, and no COMMON symbol
sec=$(arm-none-eabi-objdump -h "$tmp/all.o" | awk '$2 ~ /^\.(data|bss)/ && $3 != "00000000" { printf "%s %s; ", $2, $3 }')
[ -z "$sec" ] && ok "nothing in .data or .bss" || bad "bytes in writable sections: $sec"
com=$(arm-none-eabi-nm "$tmp/all.o" | awk '$1 == "C" || $2 == "C" || $2 == "B" || $2 == "b" || $2 == "D" || $2 == "d" { print $NF }' | tr '\n' ' ')
[ -z "$com" ] && ok "no data symbols (D, B, C)" || bad "data symbols: $com"
undef=$(arm-none-eabi-nm -u "$tmp/all.o" | awk '{ print $NF }' | sort -u | tr '\n' ' ')
other=""
for s in $undef; do
    case "$mathfns$support" in
    *" $s "*) ;;
    *) other="$other $s" ;;
    esac
done
[ -z "$other" ] && ok "undefined symbols: ${undef:-none} (math.h, and the compiler's memcpy/memset where listed)" ||
    bad "undefined symbols that are not math.h functions:$other (all: $undef)"
finish
