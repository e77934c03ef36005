"""The per-ISA translation units keep their code to themselves.

Kernel files built with ISA flags (kernels/simd_<isa>.cpp, engine/dense_<isa>.cpp)
instantiate templates of xsimd, Eigen and aimppi. A weak (inline or template)
function defined in two object files is merged by the linker, which keeps one of
them: if an AVX2 copy were kept, a CPU without AVX2 would run it from the SSE2
path. The namespace renaming in those files (#define xsimd ..., #define Eigen
...) is what keeps the copies apart; this check proves it on the built objects:
no weak code symbol defined in an ISA object is defined in any other object of
the libraries. Weak data (constant tables: 'V' and 'u' in nm) is the same bytes
whatever the flags, and is allowed.

usage: check_isa_symbols.py OBJECT...   (every object file of the libraries)
"""
import os
import re
import subprocess
import sys

ISA_OBJECT = re.compile(r"(simd_(sse2|avx2|avx512)|dense_(baseline|avx2|avx512|avx512bf16))\.cpp\.o$")


def weak_code(path):
    out = subprocess.run(["nm", "--defined-only", path], check=True, capture_output=True,
                         text=True).stdout
    syms = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[1] == "W":
            syms.add(parts[2])
    return syms


def main(objects):
    isa = [o for o in objects if ISA_OBJECT.search(os.path.basename(o))]
    if len(isa) < 2:
        print("fewer than two ISA objects among %d: nothing to check (scalar build?)" % len(objects))
        return 0
    weak = {o: weak_code(o) for o in objects}
    bad = []
    for o in isa:
        for other in objects:
            if other == o:
                continue
            for s in sorted(weak[o] & weak[other]):
                bad.append((os.path.basename(o), os.path.basename(other), s))
    for a, b, s in bad[:20]:
        demangled = subprocess.run(["c++filt", s], capture_output=True, text=True).stdout.strip()
        print("shared weak code: %s and %s: %s" % (a, b, demangled[:200]))
    print("%d ISA objects, %d others; %d weak code symbols in ISA objects, %d shared" %
          (len(isa), len(objects) - len(isa), sum(len(weak[o]) for o in isa), len(bad)))
    return 1 if bad else 0


if __name__ == "__main__":
    # CMake passes each library's objects as one ';'-separated argument.
    sys.exit(main([o for a in sys.argv[1:] for o in a.split(";") if o]))
