# The measured times and counts the README quotes, one record per measurement, each with
# its host, commit and where it is written up (benchmarks/README.md unless `source` says
# otherwise). tests/test_doc_numbers.py checks every such number of README.md against this
# file: a new measurement goes here first, then into the README.
hosts:
  intel: 2-core Intel Xeon (family 6, model 167)
  amd: 2-core AMD EPYC (family 25, model 1)
  amd26: 2-core AMD EPYC (family 26, model 2, AVX-512)

# make setup on a fresh clone (s)
make_setup:
  - {host: intel, commit: cccc7d2, seconds: 48}
  - {host: intel, commit: 08a4b78, seconds: 54}
  - {host: intel, commit: d4ae7cf, seconds: 54}
  - {host: intel, commit: d6fd1d1, seconds: 55.9}
  - {host: intel, commit: d51f5e4, seconds: 63}
  - {host: intel, commit: 9e682de, seconds: 69}

# make figures on an empty cache at 5 seeds, fresh clone (s); warm: the second run
cold_figures:
  - {host: intel, commit: d6fd1d1, seconds: 467.7, warm_seconds: 7.0, setup_seconds: 55.9}
  - {host: amd, commit: 18489a0, seconds: 1004.2}
  # a cold cache (.cache and numba's caches removed) in a working checkout, nothing else
  # running; the floor: 38.3 TFLOP of updates at 2 x 225.2 GFLOP/s (16-wide FMA peak)
  - {host: amd26, commit: c71810f, seconds: 392.1, floor_seconds: 85.0}

# make test (pytest -m "not slow", a worker per core) from a fresh clone (s)
make_test:
  - {host: intel, commit: d51f5e4, seconds: 330, passed: 646}
  - {host: intel, commit: 9e682de, seconds: 318, passed: 666}
  - {host: amd, commit: 4eeea7d, seconds: 614, passed: 759}
  - {host: amd26, commit: 77c8374, seconds: 450, passed: 954}
  # over the 600 s goal; the slowest new test (results.md's matches, 42 s) moved to make check
  - {host: amd26, commit: 5eb11f8, seconds: 624, passed: 963}

# make check (the tests marked slow) on an empty cache: it runs the whole paper first (s)
make_check:
  - {host: intel, commit: 9e682de, seconds: 424, passed: 34, skipped: 12}
  - {host: amd, commit: 4eeea7d, seconds: 1169}
