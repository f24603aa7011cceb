"""`make bench`: instruction counts, sizes and accuracy; never part of `make test`.

  host.py      the generated functions and the controller step on the host (callgrind),
               the firmware counts and sizes of make firmware-run
  kernels.py   the functions of the peer comparison, their states and the mpmath reference
  tools.py     the code generators compared: ours, SymPy, CasADi, SymForce, PyDy, hand C (hand/)
  measure.py   build, callgrind (gcc, clang), Cortex-M4F size and double ops, warnings, accuracy
  peers.py     the comparison table, the goals of issue 11, the bar chart
  programs.py  whole programs: sim_wip vs Python, the BIPED loop per cycle, generation times
"""
