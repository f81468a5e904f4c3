#!/usr/bin/env python3
"""Mutation testing of the package with cosmic-ray (requirements-dev.txt), group by group.

Each group is a set of modules and the tests that should catch their bugs, chosen so
one mutant takes seconds (the machine is small). Every group runs in its own scratch
copy of the checkout (cosmic-ray edits files in place; the checkout is never touched):
``cosmic-ray init`` enumerates the mutants, the operator filter drops the operators
listed in EXCLUDED (why: below), ``baseline`` checks the tests pass unmutated,
``exec`` runs the tests once per mutant. Results go to
``benchmarks/results/mutation_<group>.json`` (counts, score, time, every survivor
with its diff) and the summary to ``benchmarks/results/mutation.json``.

Score = killed / (mutants - equivalent), where the equivalent ones are those listed
in EQUIVALENT (module, line, operator, judged by reading the diff; reasons there).
Incompetent mutants (the mutated code does not import) count as killed, timeouts
too (a mutant that hangs the tests is detected).

    benchmarks/mutation.py --list              # groups and their tests
    benchmarks/mutation.py contact fe          # run these groups
    benchmarks/mutation.py --sample 100 bag    # a random sample of 100 mutants
    benchmarks/mutation.py --report            # re-summarise stored results

Not part of CI: it takes tens of minutes (see the results' ``wall_s``).
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
PY = sys.executable
PYTEST = f"{PY} -m pytest -x -q -p no:cacheprovider -p no:randomly"

# name -> (modules to mutate, test command, extra environment)
# NUMBA_DISABLE_JIT for the contact laws: the same arithmetic in Python, so a mutant
# costs ~2 s instead of a 5-10 s recompilation of the law, the dispatch and the force
# helper (the compiled path is compared to the same laws by test_independent).
GROUPS = {
    "contact": (["rotor_rub_sim/core/contact"],
                f"{PYTEST} test/test_contact_laws.py test/test_independent.py "
                "-k 'not contact_on_response and not impact_velocity and not initial_penetration'",
                {"NUMBA_DISABLE_JIT": "1"}),
    "dispatch": (["rotor_rub_sim/core/contact/dispatch.py", "rotor_rub_sim/core/contact/registry.py",
                  "rotor_rub_sim/core/contact/__init__.py"],
                 f"{PYTEST} test/test_contact_laws.py test/test_independent.py "
                 "-k 'not contact_on_response and not impact_velocity and not initial_penetration'",
                 {"NUMBA_DISABLE_JIT": "1"}),
    "fe": (["rotor_rub_sim/core/fe.py"],
           f"{PYTEST} test/test_independent.py test/test_model.py "
           "-k 'element or assembled or unbalance or augmented or test_model'", {}),
    "frequency": (["rotor_rub_sim/core/frequency.py"],
                  f"{PYTEST} test/test_independent.py test/test_model.py "
                  "-k 'unbalance or frequency_response or excites'", {}),
    # + test_propagator: every tabled length against scipy's expm of that length
    "propagator": (["rotor_rub_sim/core/propagator.py"],
                   f"{PYTEST} test/test_propagator.py test/test_independent.py test/test_modal.py "
                   "-k 'augmented or modal_run_equals_dense or modal_tables or test_propagator'",
                   {}),
    "params": (["rotor_rub_sim/core/params.py"],
               f"{PYTEST} test/test_params.py test/test_param_docs.py test/test_doctests.py "
               "test/test_cli_input.py -k '(not docstring_examples or params) and "
               "(not test_cli_input or unknown_keys)'", {}),
    "modal": (["rotor_rub_sim/core/modal.py", "rotor_rub_sim/core/modal_tables.py"],
              f"{PYTEST} test/test_model.py test/test_modal.py "
              "test/test_faults.py::test_cross_coupling_onset_from_eigenvalues_and_time_response",
              {}),
    # the kernel itself is not mutated here, so its numba cache (keyed on the jitted
    # sources) stays valid: one compilation in the baseline, then ~1 s loads
    "transducers": (["rotor_rub_sim/core/transducers.py"],
                    f"{PYTEST} test/test_transducers.py test/test_param_docs.py "
                    "-k 'not analyze_reads'", {}),   # the schema rows' documented ranges
    "faults": (["rotor_rub_sim/core/faults"],
               f"{PYTEST} test/test_faults.py -k 'not radau'", {}),
    # + the engines (test_engine), the run-ups against their stored independent
    # references (test_speed_change) and the truncated model against the full one
    "simulator": (["rotor_rub_sim/core/simulator.py", "rotor_rub_sim/core/runs.py"],
                  f"{PYTEST} test/test_integrator.py test/test_faults.py test/test_engine.py "
                  "test/test_speed_change.py test/test_modal.py "
                  "-k '(not radau and not matches_ross) and (not test_modal or truncat)'", {}),
    # the kernel interpreted (NUMBA_DISABLE_JIT: the same arithmetic in Python, no 15-30 s
    # recompilation per mutant); test_faults checks its fault inputs (crack, misalignment,
    # cross coupling; against Radau too), test_modal's dense-vs-modal runs the dense path,
    # test_integrator the rest against the frequency-domain solution, energy
    # conservation, block partitions, exact sample and Poincare times, a standstill
    # (round 9) the independent reference's tests (test_independent: matrices, unbalance
    # with the speed-change terms and the contact laws written again from the paper;
    # test_speed_change: run-ups and coast-downs against it) are the suite's own check of
    # the kernel's physics and run too (~60 s CPU interpreted); before, a kernel mutant
    # met only the integrator, fault and modal tests. First (round 10, ~2 s): the kernel
    # on point masses against walls (test_kernel_masses: closed-form bounce, a point at
    # rest in contact, friction in a ramp, events, sections, buffers, sub-step counts)
    "kernel": (["rotor_rub_sim/core/kernel.py"],
               f"{PYTEST} test/test_kernel_masses.py test/test_faults.py test/test_modal.py "
               "test/test_integrator.py "
               "test/test_independent.py test/test_speed_change.py "
               "-k 'not matches_ross and (not radau or faults_match_radau or "
               "independent_radau) and "
               "(not test_modal or modal_run_equals_dense)'",
               {"NUMBA_DISABLE_JIT": "1"}),
    # signals: test_machinery's three bag tests (record a run, analyse it, plot it:
    # ~35 s, they test bag/analysis and the figures) are left out, so a surviving
    # mutant costs ~15 s; the fast hand-computed tests run first (-x stops there)
    "signals": (["rotor_rub_sim/signals"],
                f"{PYTEST} test/test_tracking_segments.py test/test_spectrum.py "
                "test/test_poincare.py test/test_classify.py test/test_machinery.py "
                "-k 'not analyze_segments and not coast_down and not sweep_1x'", {}),
    "cdr": (["rotor_rub_sim/wire/cdr.py"],
            f"{PYTEST} test/test_cdr_layout.py test/test_messages.py", {}),
    # the contract messages <-> CDR bytes, against rclpy's and rosbags' serializers
    # (~3 s); not the timing test (a loaded machine fails it: a false kill) nor the DDS
    # round trip (up to 15 s, and the bytes it sends are the ones checked against rclpy)
    "messages": (["rotor_rub_sim/wire/messages.py"],
                 f"{PYTEST} test/test_messages.py "
                 "-k 'not encoding_is_fast and not raw_publish'", {}),
    # the bag layer after its split (the stored bag result is of the former rosbag2.py)
    "bag": ([f"rotor_rub_sim/bag/{m}.py" for m in ("writer", "reader", "metadata", "info",
                                                   "recover", "scan")],
            f"{PYTEST} test/test_bag_units.py test/test_bag_metadata.py test/test_bag.py", {}),
    # the bag modules above the file format: direct recording, the bag analysis and its
    # hold / ramp segments; their unit tests on hand-made inputs (~5 s) and the quick
    # label and truth round trips run first, then the bag analysis tests (~85 s for a
    # survivor: a sample)
    "bag_rest": ([f"rotor_rub_sim/bag/{m}.py" for m in ("direct", "analysis", "segments")],
                 f"{PYTEST} test/test_bag_analysis_units.py test/test_transducers.py "
                 "test/test_analyze.py test/test_machinery.py "
                 "-k '(not test_transducers or direct_recording or analyze_reads or "
                 "simulate_out) and not foxglove and not sweep_1x'", {}),
    # the Radau reference (core/reference.py) against the fast integrator: the tests
    # that compare the two (contact forces, Poincare points, onsets; every fault)
    "reference": (["rotor_rub_sim/core/reference.py"],
                  f"{PYTEST} test/test_integrator.py test/test_faults.py -k radau", {}),
    # the sample blocks and the named array slots, by the simulator's tests (a slots
    # mutant changes the jitted sources' stamp: the kernel recompiles once for it)
    "blocks": (["rotor_rub_sim/core/blocks.py", "rotor_rub_sim/core/slots.py"],
               f"{PYTEST} test/test_integrator.py test/test_faults.py "
               "-k 'not radau and not matches_ross'", {}),
    "schema": (["rotor_rub_sim/core/schema.py"],
               f"{PYTEST} test/test_schema.py test/test_params.py test/test_param_docs.py test/test_doctests.py "
               "test/test_cli_input.py -k '(not docstring_examples or params or schema) and "
               "(not test_cli_input or unknown_keys)'", {}),
    "labels": (["rotor_rub_sim/core/labels.py"],
               f"{PYTEST} test/test_transducers.py -k 'labels or timeline'", {}),
    # the numba cache keyed on all the jitted sources: its tests copy the package and
    # compile in fresh processes (~35 s a survivor)
    "jit_cache": (["rotor_rub_sim/core/jit_cache.py"], f"{PYTEST} test/test_kernel_cache.py", {}),
    # @njit compiled on demand: the two engines against each other, auto's choice, a
    # short simulate without numba, and the cache flag (not the package-copy test: ~90 s)
    "jit": (["rotor_rub_sim/core/jit.py"],
            f"{PYTEST} test/test_engine.py test/test_kernel_cache.py "
            "-k 'not edited_law'", {}),
}

# Operators not applied, and why:
# - binary operators replaced by //, %, <<, >>, &, |, ^: on the float arithmetic of
#   this code they raise TypeError or are killed by any test touching the line
#   (sampled: all killed), and they are ~60 % of all mutants;
# - "is" / "is not" for comparisons of numbers: not a bug anyone writes here;
# - removing a decorator: @njit off is the same arithmetic (equivalent by design),
#   @dataclass / @property off breaks every caller (always killed).
EXCLUDED = [r"core/ReplaceBinaryOperator_.*_(FloorDiv|Mod|LShift|RShift|BitOr|BitAnd|BitXor)$",
            r"core/ReplaceComparisonOperator_.*_(Is|IsNot)$",
            r"core/RemoveDecorator"]

# (module path, line, operator or fnmatch pattern) -> why the mutant cannot change
# behaviour (judged from its diff)
_ANNOTATION = ("a local / attribute annotation inside a function is never evaluated "
               "(PEP 526): 'bytes | str' -> 'bytes + str' changes nothing")
# found by rule, not listed: '|' -> '-', '+', ... inside an annotation that is never
# evaluated (see _unevaluated_bitor_lines)
_ANNOTATION_RULE = ("'|' in an annotation Python never evaluates (a string under 'from "
                    "__future__ import annotations', or a local variable annotation): "
                    "'X | None' -> 'X - None' changes nothing")
# a value may be (reason, text): then only the mutant whose changed line holds that text
EQUIVALENT: dict[tuple[str, int, str], str | tuple[str, str]] = {
    ("rotor_rub_sim/core/fe.py", 163, "core/NumberReplacer"):
        ("ndof as M.shape[-1] for M.shape[0]: M is square (ndof x ndof)",
         "return self.M.shape[ -1]"),
    ("rotor_rub_sim/core/fe.py", 98, "core/ReplaceBinaryOperator_Add_Sub"):
        "base - X with X = 0 (the x DOF's offset in the node) is base + X",
    ("rotor_rub_sim/wire/cdr.py", 32, "core/ReplaceBinaryOperator_BitOr_*"): _ANNOTATION,
    **{("rotor_rub_sim/core/params.py", line, "core/ReplaceBinaryOperator_BitOr_*"):
       "an annotation under 'from __future__ import annotations' is a string, never "
       "evaluated" for line in (120, 207, 247, 177, 326)},
    **{("rotor_rub_sim/core/params.py", line, op):
       "== / != against the REQUIRED sentinel (schema._Missing defines no __eq__): "
       "identity, as is / is not"
       for line, op in ((342, "core/ReplaceComparisonOperator_Is_Eq"),
                        (244, "core/ReplaceComparisonOperator_IsNot_NotEq"))},
    **{("rotor_rub_sim/bag/rosbag2.py", line, "core/ReplaceBinaryOperator_BitOr_*"):
       "an annotation under 'from __future__ import annotations' is a string, never "
       "evaluated" for line in (171, 342)},
    **{("rotor_rub_sim/signals/classify.py", line, "core/ReplaceBinaryOperator_BitOr_*"):
       "an annotation under 'from __future__ import annotations' is a string, never "
       "evaluated" for line in (340, 384)},
    ("rotor_rub_sim/wire/cdr.py", 63, "core/ReplaceBinaryOperator_BitOr_*"): _ANNOTATION,
    ("rotor_rub_sim/core/params.py", 190, "core/ReplaceFalseWithTrue"):
        "_items(..., create=False) default: its one caller (_containers) always passes "
        "create, so the default is never used",
    ("rotor_rub_sim/bag/scan.py", 38, "core/NumberReplacer"):
        ("CHUNK_FIXED 41 instead of 40 (one term + 1): it only refuses a 40-byte chunk "
         "record, i.e. one with no compression name and no data, whose CRC (of nothing) "
         "is 0, which chunk_at refuses anyway; the - 1 variants are killed",
         ("= 9 + 8 + 8 + 4 + 4 + 8", "= 8 + 9 + 8 + 4 + 4 + 8", "= 8 + 8 + 9 + 4 + 4 + 8",
          "= 8 + 8 + 8 + 5 + 4 + 8", "= 8 + 8 + 8 + 4 + 5 + 8", "= 8 + 8 + 8 + 4 + 4 + 9")),
    # 355: the line in the first bag run; 360: where it is now
    **{("rotor_rub_sim/bag/scan.py", line, "core/NumberReplacer"):
       ("_next_chunk from pos instead of pos + 1: it is called only where _head(pos) found "
        "no plausible record, and chunk_at(pos) needs the same (chunk opcode, end within "
        "the limit), so the search fails at pos and goes on at pos + 1 anyway",
        "_next_chunk(buf, pos + 0, limit)") for line in (355, 360)},
    # bag keys as judged (first line) and where the same text is now (second); the text
    # guards keep a key from judging whatever else moved onto its old line
    **{("rotor_rub_sim/bag/recover.py", line, "core/NumberReplacer"):
       ("scans[-1] for scans[0] where the bag is one file: files = [path], one scan",
        "scans[ -1]") for line in (161, 165, 166)},
    **{("rotor_rub_sim/bag/metadata.py", line, "core/NumberReplacer"):
       ("FileStats.size_bytes default: every FileStats whose size is read gets it set first "
        "(writer close, recover's salvage, info.file_summary); recover's _summary_stats "
        "leaves it unset but only its counts are used", "size_bytes: int = ")
       for line in (120, 124)},
    **{("rotor_rub_sim/bag/metadata.py", line, "core/ReplaceUnaryOperator_USub_Invert"):
       ("split_index of a name without _<i>: ~1 = -2 instead of -1; only its order against "
        "the split numbers >= 0 matters, and both sort first", "if match else ~1")
       for line in (222, 226)},
    ("rotor_rub_sim/signals/tracking.py", 130, "core/NumberReplacer"):
        ("reshape(-2, nc): numpy (2.x here) takes any negative size as the unknown one, "
         "like -1", "reshape(- 2, nc)"),
    ("rotor_rub_sim/signals/classify.py", 274, "core/ReplaceBinaryOperator_FloorDiv_Add"):
        ("idx + n for idx // n in the curve test: the indices of class i are i + n j; the "
         "three-gap share counts equal index steps between angular neighbours, unchanged "
         "by any k -> a k + b, and both are such maps of j", "idx[classes == i] + n)"),
    ("rotor_rub_sim/signals/spectrum.py", 239, "core/ReplaceComparisonOperator_Gt_Eq"):
        "dominant_lines' early return 'not any(amp == 0)': amp[0] is zeroed just before, so "
        "it never returns early; without a positive bin (all zero, or NaN) find_peaks finds "
        "no peak above 0.05 * max, so the result is [] either way",
    ("rotor_rub_sim/core/params.py", 302, "core/ReplaceComparisonOperator_Eq_LtE"):
        "unknown_keys: every pattern in 'fits' has len(p) >= len(path) (the filter just "
        "above), so len(p) <= len(path) is len(p) == len(path)",
    ("rotor_rub_sim/core/modal_tables.py", 141, "core/ReplaceBinaryOperator_Add_Div"):
        ("k / 1 >= N for k + 1 >= N: LAPACK returns a complex pair of a real matrix with "
         "the positive imaginary part first and its conjugate next, so an eigenvalue with "
         "Im > 0 is never the last one and the guard never decides", "if k / 1 >= N"),
    ("rotor_rub_sim/core/modal_tables.py", 141, "core/ReplaceComparisonOperator_NotEq_Lt"):
        ("lam[k + 1] < conj(lam[k]) for !=: LAPACK (dgeev) stores a complex pair of a real "
         "matrix as wr +- i wi in consecutive slots, so the next one IS the exact conjugate "
         "(k + 1 kept too: keep depends on |lambda| and on the angle flag, equal for both), "
         "and both comparisons are False", "lam[k + 1] < np.conj(lam[k])"),
    ("rotor_rub_sim/core/modal_tables.py", 141, "core/ReplaceOrWithAnd"):
        ("'k + 1 >= N and ...' for 'or': both halves are always False (LAPACK puts a "
         "positive-imaginary eigenvalue's exact conjugate right after it, see the entries "
         "above), so the guard is False either way", "if k + 1 >= N and lam[k + 1]"),
    ("rotor_rub_sim/core/modal_tables.py", 132, "core/ReplaceComparisonOperator_NotEq_Lt"):
        ("ang.sum() < 2 for != 2: more than two flags needs a rotor mode with a shaft-angle "
         "component; A is block upper triangular (the angle rows are zero in the rotor "
         "columns), so the rotor eigenvectors' angle part is zero, and LAPACK keeps it an "
         "exact 0 (measured: at the undamped critical speed to the last bit, with and without "
         "unbalance, where a rotor eigenvalue IS +-i Omega), so only < 2 ever decides",
         "if ang.sum() < 2:"),
    ("rotor_rub_sim/core/modal_tables.py", 114, "core/ReplaceBinaryOperator_Mul_Pow"):
        ("the velocity scale's max over A[n:2 ** n, :n] for A[n:2 * n, :n]: N = 2 n + 2 <= "
         "2 ** n, so the slice runs to the end and adds the two shaft-angle rows, which are "
         "zero in the rotor columns: the same max", "A[n:2 ** n, :n]"),
    ("rotor_rub_sim/core/modal_tables.py", 205, "core/NumberReplacer"):
        ("dense_as_kernel_tables' N = Phi.shape[2] for shape[1]: Phi is (L, N, N), square",
         "tab.Phi.shape[ 2]"),
    **{("rotor_rub_sim/core/modal.py", line, "core/ReplaceComparisonOperator_Gt_GtE"):
       ("the whirl-root filter Im lambda >= tol for > tol (tol = 1e-6 max(1, 1e-9 "
        "|lambda|max) > 0): they differ only for an eigenvalue whose imaginary part is "
        "bit for bit tol; real roots have Im exactly 0, below it",
        "keep = lam.imag >= 1e-6 * max(") for line in (52, 123)},
    ("rotor_rub_sim/core/modal.py", 105, "core/ReplaceComparisonOperator_Eq_GtE"):
        ("critical_speeds' stop 'len(found) >= n' for '== n': found's keys are branches "
         "0..n-1, so it never holds more than n", "if len(found) >= n:"),
    ("rotor_rub_sim/core/modal.py", 38, "core/ReplaceBinaryOperator_FloorDiv_Pow"):
        "_whirl's node count ndof ** 4 for ndof // 4: it only caps vec[0::4] (ndof / 4 "
        "entries), and any cap >= ndof / 4 takes all of them",
    ("rotor_rub_sim/core/modal.py", 42, "core/ReplaceComparisonOperator_Lt_LtE"):
        "_whirl's 'forward if s < 0' as s <= 0: s = sum Im(conj(x) y) is exactly 0 only for a "
        "planar mode (x and y in phase at every node), which whirls neither way; either "
        "word is as right for it",
    ("rotor_rub_sim/core/modal.py", 86, "core/NumberReplacer"):
        "critical_speeds' grid 199 / 201 for 200: the grid only brackets each crossing, "
        "Brent's method then finds it to 1e-9 rad/s either way",
    ("rotor_rub_sim/core/transducers.py", 205, "core/NumberReplacer"):
        ("reshape(-2): numpy (2.x here) takes any negative size as the unknown one",
         "reshape(- 2)"),
    ("rotor_rub_sim/core/faults/inputs.py", 84, "core/NumberReplacer"):
        ("crk_par = np.zeros(13): one trailing zero more; the kernel and forces() read "
         "indices 0-11 only", "np.zeros( 13)"),
    ("rotor_rub_sim/core/faults/inputs.py", 61, "core/ReplaceBinaryOperator_Mul_Div"):
        ("_mis_from_par's p[5] / sg for p[5] * sg: sg is an arm's sign, +1.0 or -1.0 "
         "(misalignment.kernel_parameters), and x / +-1 is x * +-1 exactly in IEEE arithmetic",
         "fx += p[5] / sg * r * sn"),
    **{("rotor_rub_sim/core/faults/misalignment.py", line, "core/ReplaceBinaryOperator_Add_Sub"):
       ("misalignment_force's angular term at theta - pi + 4 a for theta + pi + 4 a: cos and "
        "sin have period 2 pi, so the two angles give the same value (to round-off)",
        "(th - math.pi + 4 * a)") for line in (78, 79)},
    ("rotor_rub_sim/core/faults/crack.py", 81, "core/ReplaceComparisonOperator_Eq_GtE"):
        ("breathing's model >= 'mayes' for == 'mayes': the model is one of CRACK_MODELS "
         "(the schema's choices; the kernel path passes 'gasch' or 'mayes'), and 'gasch' < "
         "'mayes' as text, so >= is ==", 'if model >= "mayes":'),
    ("rotor_rub_sim/core/faults/__init__.py", 55, "core/ReplaceComparisonOperator_Gt_NotEq"):
        "ecc != 0 for ecc > 0: eccentricities are validated >= 0 (schema row "
        "[0, 0.01]), before and after an unbalance step",
    ("rotor_rub_sim/core/simulator.py", 326, "core/NumberReplacer"):
        ("the tables' LRU key rounds speed / accel to 9 decimals; 10 (or 8) only changes "
         "whether two values within ~1e-9 of each other share an entry (a shared entry is "
         "the tables of a speed / accel that close)", ("round(speed, 10)", "round(speed, 8)",
                                             "round(accel, 10)", "round(accel, 8)")),
    ("rotor_rub_sim/core/modal_tables.py", 38, "core/NumberReplacer"):
        ("COND_LIMIT 1e8 +- 1: only an eigenbasis whose condition number lies within 1 of "
         "1e8 takes the other path (modal or dense), and both give the answer to ~1e-8 there",
         ("COND_LIMIT = 100000001.0", "COND_LIMIT = 99999999.0")),
    ("rotor_rub_sim/core/propagator.py", 123, "core/ReplaceComparisonOperator_Gt_NotEq"):
        "j != 1 for j > 1 with j in range(1, 16): the same",
    ("rotor_rub_sim/core/propagator.py", 131, "core/NumberReplacer"):
        ("q = -1 without fault loads: the slices [m - q:] = [m + 1:] and [m:] of an "
         "m-column array are both empty", "q = -1 if input_loads is None"),
    ("rotor_rub_sim/bag/scan.py", 222, "core/NumberReplacer"):
        "'start == 0 or not 8 <= start <= footer_at': any start below len(MAGIC) = 8 is "
        "refused by the range test anyway, so 'start == -1' / '== 1' change nothing",
    ("rotor_rub_sim/bag/scan.py", 227, "core/NumberReplacer"):
        ("'start == 0 or not 8 <= start <= footer_at' (the line 222 entry's, moved): any "
         "start below len(MAGIC) = 8 is refused by the range test anyway, so 'start == -1' "
         "/ '== 1' change nothing", ("start == -1", "start == 1")),
    ("rotor_rub_sim/bag/reader.py", 66, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("statistics.message_count <= 0 for == 0: MCAP's message_count is a uint64, read "
         "unsigned, never below 0", "message_count <= 0"),
    # 341 when judged; the line is 346 now (the key was stale)
    **{("rotor_rub_sim/bag/scan.py", line, "core/ReplaceComparisonOperator_Eq_GtE"):
       ("head[0] >= DATA_END: DATA_END (0x0F) is the largest MCAP opcode and _head returns "
        "None for unknown opcodes, so >= is ==", "head[0] >= Opcode.DATA_END")
       for line in (341, 346)},
    **{("rotor_rub_sim/bag/metadata.py", line, "core/NumberReplacer"):
       ("end_ns: 'message_count == -1 or stamp > end_ns' on the first message: end_ns "
        "starts at 0 and MCAP log times are unsigned, so stamp > 0 or stamp == 0 = end_ns "
        "give the same end", "message_count == -1 or stamp_ns > self.end_ns")
       for line in (133, 137)},
    **{("rotor_rub_sim/bag/recover.py", line, "core/ReplaceComparisonOperator_Lt_LtE"):
       ("_is_mcap reads the first len(MAGIC) bytes only when scan.magic_ok is False; "
        "scan_file sets magic_ok from those same bytes, so a full-length start never "
        "equals MAGIC there and '<=' is '<'", "len(start) <= len(MAGIC)")
       for line in (73, 75)},
    # bag@held-out4
    ("rotor_rub_sim/bag/scan.py", 336, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("scan_file's 'size <= 0' for 'size == 0': size is os.stat's st_size of the file, "
         "which is never negative", "if size <= 0:"),
    ("rotor_rub_sim/bag/recover.py", 123, "core/NumberReplacer"):
        ("_outcome's 'message_count=stats.message_count if stats else -1' for 'else 0': its "
         "three callers all pass a FileStats (_summary_stats', _write_salvage's), a "
         "dataclass with no __len__ / __bool__, always true: the else never runs",
         ("if stats else -1", "if stats else 1")),
    ("rotor_rub_sim/core/contact/dispatch.py", 34, "core/ReplaceComparisonOperator_Eq_LtE"):
        "law_id <= first in the dispatch chain: the step of law k is reached only by ids "
        ">= k (the earlier steps returned), so <= is ==",
    ("rotor_rub_sim/core/contact/dispatch.py", 25, "core/ReplaceComparisonOperator_Eq_GtE"):
        "first >= last index: _chain recurses from 0 and stops at the last index, so "
        "first never exceeds it",
    ("rotor_rub_sim/core/contact/dispatch.py", 40, "core/NumberReplacer"):
        "_chain(-1): a first step for id -1 (never passed) in front of the whole chain",
    ("rotor_rub_sim/core/contact/registry.py", 21, "core/ReplaceTrueWithFalse"):
        "Law(frozen=False): nothing assigns to a Law, so the records behave the same",
    # the dispatch before the registry (if/elif on 0..3), as the 'contact' run saw it
    ("rotor_rub_sim/core/contact/dispatch.py", 27, "core/ReplaceComparisonOperator_Eq_LtE"):
        "law_id <= 0: ids are LAW_IDS indices, never negative, so <= 0 is == 0",
    ("rotor_rub_sim/core/contact/dispatch.py", 29, "core/ReplaceComparisonOperator_Eq_LtE"):
        "law_id <= 1 after law_id == 0 returned: ids are LAW_IDS indices >= 0, so only 1 "
        "reaches it",
    ("rotor_rub_sim/core/contact/dispatch.py", 31, "core/ReplaceComparisonOperator_Eq_LtE"):
        "law_id <= 2 after 0 and 1 returned: only 2 reaches it",
    ("rotor_rub_sim/core/contact/dispatch.py", 33, "core/ReplaceComparisonOperator_Eq_LtE"):
        "law_id <= 3 after 0, 1, 2 returned: only 3 reaches it",
    **{(f"rotor_rub_sim/core/contact/{law}.py", line, "core/ReplaceComparisonOperator_LtE_Lt"):
       "delta < 0 instead of <= 0: at delta = 0 the law's own formula gives 0 (delta^1.5 "
       "or k delta times a finite bracket, v_impact floored > 0)"
       for law, line in (("lankarani_nikravesh", 15), ("hunt_crossley", 11), ("flores", 11),
                         ("piecewise_linear", 12))},
    **{(f"rotor_rub_sim/core/contact/{law}.py", line, "core/ReplaceFalseWithTrue"):
       "fastmath=True on a law: the same operations, reassociation allowed (round-off "
       "level); the group runs with the JIT off, where the flag does nothing"
       for law, line in (("lankarani_nikravesh", 13), ("hunt_crossley", 9), ("flores", 9),
                         ("piecewise_linear", 10), ("lankarani_nikravesh_printed", 14))},
    **{(f"rotor_rub_sim/core/contact/{law}.py", line, "core/ReplaceComparisonOperator_Gt_GtE"):
       "f >= 0 instead of f > 0 in the clamp: at f = 0 both return zero"
       for law, line in (("lankarani_nikravesh", 18), ("hunt_crossley", 14), ("flores", 14),
                         ("lankarani_nikravesh_printed", 19))},
    **{("rotor_rub_sim/core/frequency.py", 36, op):
       "backward-whirl half of the orbit: every rotor of this package is isotropic (one "
       "stiffness and damping per support for x and y), so it is 0 to round-off and "
       "scaling it (/1, /3) or squaring it leaves the radius unchanged"
       for op in ("core/NumberReplacer", "core/ReplaceBinaryOperator_Div_Pow",
                  "core/ReplaceBinaryOperator_Div_Mul")},
    **{("rotor_rub_sim/core/labels.py", line, "*"):
       "labels._present_faults is the fallback for a tree without core.faults; this tree "
       "has it (active_faults calls core.faults.active_faults), so the function never runs"
       for line in range(38, 55)},
    ("rotor_rub_sim/core/labels.py", 31, "core/ExceptionReplacer"):
        "the 'except ImportError' of 'from .faults import active_faults': the import "
        "succeeds on this tree, so the handler never runs whatever it catches",
    ("rotor_rub_sim/core/labels.py", 132, "core/ReplaceTrueWithFalse"):
        "_same_faults' json.dumps(parameters, sort_keys=False): both lists it compares are "
        "active_faults of the same params (at t and at infinity), whose parameter dicts "
        "are built in the same key order, so the unsorted texts are equal iff the sorted are",
    ("rotor_rub_sim/core/schema.py", 66, "core/NumberReplacer"):
        ("_bound's sign '-' if k < 1 for k < 0: k is a non-zero integer there (v != 0, "
         "k == round(k)), so k < 1 is k < 0", '"-" if k < 1 else'),
    ("rotor_rub_sim/core/schema.py", 152, "core/ReplaceComparisonOperator_Eq_GtE"):
        ("_check_scalar's kind >= 'str' for == 'str': the kind is one of KINDS (Spec "
         "checks it; 'floats' arrives as 'float'), and 'str' is the largest of them as "
         "text ('bool' < 'float' < 'floats' < 'int' < 'str'), so >= is ==",
         'elif kind >= "str":'),
    ("rotor_rub_sim/core/schema.py", 176, "core/ReplaceComparisonOperator_Is_Eq"):
        "validate_value's spec.default == REQUIRED: _Missing defines no __eq__ (identity) "
        "and no default is an array, so == is is",
    **{("rotor_rub_sim/core/slots.py", line, "core/NumberReplacer"):
       (f"{name} 6 for 5: the array gets one slot more that nothing writes or reads (the "
        "kernel and the simulator index it by the named slots 0-4, stats_dict reads "
        "STAT_NAMES' five)", f"{name} = 6")
       for line, name in ((16, "GLOB_SIZE"), (24, "STATS_SIZE"))},
    ("rotor_rub_sim/core/blocks.py", 76, "core/NumberReplacer"):
        ("cat's parts[-1] for parts[0] under 'if len(parts) == 1': the same element",
         "return parts[ -1]"),
    ("rotor_rub_sim/core/reference.py", 249, "core/ReplaceBinaryOperator_BitAnd_Add"):
        ("reference sample()'s first piece (a = 0) selecting every time ((t >= a) + (t <= b) "
         "is all True): the pieces cover [0, T] in order, so every later time is written "
         "again by its own piece (states and forces, with that piece's contact modes)",
         "(times >= a) + (times <= b)"),
    ("rotor_rub_sim/core/reference.py", 226, "core/ReplaceComparisonOperator_Lt_LtE"):
        ("the piece loop's t < T - 1e-15 as <=: a piece that is not stopped by an event ends "
         "at T exactly, and T <= T - 1e-15 is false for any run longer than ~1e-2 s",
         "while t <= T - 1e-15:"),
    ("rotor_rub_sim/core/reference.py", 103, "core/NumberReplacer"):
        ("misalignment_force(...)[:, -1] for [:, 0]: called with one angle, its result has "
         "one column", "th)[:, -1]"),
    **{("rotor_rub_sim/core/jit.py", line, "core/ReplaceComparisonOperator_Lt_NotEq"):
       ("compiled's 'len(_DISPATCHERS) != len(_OPTIONS)' for '<': a dispatcher is made "
        "only for a recorded function, so there are never more dispatchers than records",
        "if len(_DISPATCHERS) != len(_OPTIONS):") for line in (51, 53)},
    ("rotor_rub_sim/core/jit.py", 51, "core/ReplaceComparisonOperator_Lt_LtE"):
        ("compiled's outer check '<=' for '<': every call then takes the lock and the inner "
         "check finds the dispatchers built (no second build): the same dispatcher, a lock "
         "more per kernel call", "    if len(_DISPATCHERS) <= len(_OPTIONS):"),
    ("rotor_rub_sim/core/jit.py", 47, "core/ReplaceComparisonOperator_Is_Eq"):
        ("compiled's 'd == fn' for 'd is fn': numba's dispatchers define no __eq__, so == is "
         "identity", "if any(d == fn for d in _DISPATCHERS.values()):"),
    ("rotor_rub_sim/signals/poincare.py", 126, "core/NumberReplacer"):
        ("_phase_crossings' first guess at the bracket's start instead of the secant point: "
         "8 clipped Newton steps on the spline of an increasing angle within one sample "
         "converge to the same root either way (measured on a ramp with a wobble: "
         "2e-16 s apart, 2e-12 of a sample); the guess only saves iterations",
         "* (t[i + 0] - t[i])"),
    ("rotor_rub_sim/core/simulator.py", 146, "core/ReplaceBinaryOperator_Mul_Pow"):
        ("the fault columns of the initial input vector from 2 ** P for 2 * P: the schema "
         "fixes P = 2 convex points (params.CONTAINERS), and 2 ** 2 == 2 * 2",
         "self.f[2 ** len(self.points):]"),
    ("rotor_rub_sim/core/simulator.py", 447, "core/ReplaceBinaryOperator_Div_Add"):
        ("_buffers' Poincare capacity (an upper estimate of the sections a call can meet) made larger: the same points, a bigger buffer", "* dur + (2 * np.pi)) + 4"),
    ("rotor_rub_sim/core/simulator.py", 447, "core/NumberReplacer"):
        ("_buffers' Poincare capacity (an upper estimate of the sections a call can meet) made larger: the same points, a bigger buffer (+ 5 for + 4)", "/ (2 * np.pi)) + 5"),
    ("rotor_rub_sim/core/simulator.py", 316, "core/ReplaceComparisonOperator_Gt_GtE"):
        ("energy()'s Hertz term for d >= 0 instead of d > 0: 0.4 k d^2.5 is 0 at d = 0",
         "d >= 0:"),
    ("rotor_rub_sim/core/simulator.py", 243, "core/NumberReplacer"):
        ("set_state's output buffer for _forces sized 4 P for 3 P: _forces reads o[3 j .. "
         "3 j + 2] only", "np.zeros( 4 * len(self.points))"),
    ("rotor_rub_sim/core/simulator.py", 358, "core/NumberReplacer"):
        ("the table cache keyed on speed or accel to 1e-10 instead of 1e-9: more misses, "
         "each rebuilding the same tables at that speed and accel",
         ("key = (round(speed, 10)", "round(accel, 10))")),
    ("rotor_rub_sim/core/simulator.py", 502, "core/ReplaceComparisonOperator_NotEq_Gt"):
        ("the ramp-end snap (speed = target within 1e-9) for accel > 0 only: a coast-down "
         "lands exactly on the grid's last sample or, within 1e-9, the next segment is a "
         "one-sample ramp of the remaining < 1e-9 rad/s to the target: the same speeds",
         "and accel > 0.0 \\"),
    ("rotor_rub_sim/core/simulator.py", 38, "core/NumberReplacer"):
        ("TABLE_CACHE_SIZE 7 or 9 for 8: how many table sets the LRU keeps; a miss rebuilds "
         "the same tables", ("TABLE_CACHE_SIZE = 7", "TABLE_CACHE_SIZE = 9")),
    ("rotor_rub_sim/core/simulator.py", 377, "core/NumberReplacer"):
        ("the basis key to 1e-8 rad/s for 1e-9: two segments within 5e-9 rad/s would share "
         "a basis; ramp segments differ by >= RAMP_SEGMENT_DSPEED / a sample's speed step "
         "and steady runs by the speeds given (a basis that close is the same to round-off)",
         "return (round(speed, 8)"),
    ("rotor_rub_sim/core/simulator.py", 511, "core/NumberReplacer"):
        ("_block's times for n + 1 samples: the block takes t[:n_rec], the recorded ones",
         "np.arange(1, n_samples + 2)"),
    ("rotor_rub_sim/core/simulator.py", 476, "core/ReplaceBinaryOperator_Sub_Add"):
        ("the projection Tinv (z + R f) for Tinv (z - R f): Tinv R = 0 (the kept modes' left "
         "eigenvectors are orthogonal to the dropped modes' right eigenvectors R is made "
         "of; measured |Tinv R| 2e-23 against |Tinv| |R| 1e-6 at 24 elements), so both give "
         "the same q; the minus is the form that reads right", "tab.Tinv @ (self.z + tab.R @ self.f)"),
    ("rotor_rub_sim/core/runs.py", 35, "core/NumberReplacer"):
        ("SimulationResult.kernel_load_s's default: the one constructor (simulate) always "
         "passes the measured load", "kernel_load_s: float = -1.0"),
    ("rotor_rub_sim/core/simulator.py", 447, "core/ReplaceBinaryOperator_Div_Mul"):
        ("_buffers' Poincare capacity 'dur * (2 pi)' for 'dur / (2 pi)': 4 pi^2 times more "
         "room for the same sections (an estimate of the most there can be); the points "
         "recorded are the same, only the buffer is larger", "* dur * (2 * np.pi)) + 4"),
    ("rotor_rub_sim/core/faults/crack.py", 97, "core/NumberReplacer"):
        ("gravity_load's np.zeros(M.shape[1]) for M.shape[0]: M is the square mass matrix",
         "a = np.zeros(M.shape[ 1])"),
    ("rotor_rub_sim/core/faults/misalignment.py", 29, "core/ReplaceBinaryOperator_Add_Mul"):
        ("PARAM_LEN 7 * 5 * 3 for 7 + 5 * 3: it sizes only the zero placeholder of mis_par "
         "when misalignment is off (faults/inputs.py), which the kernel never reads then; "
         "when on, kernel_parameters' own 22 values are passed", "PARAM_LEN = 7 * 5 * len(ARMS)"),
    ("rotor_rub_sim/core/jit_cache.py", 43, "core/NumberReplacer"):
        "_stamp's lru_cache maxsize 7 / 9 for 8: a memo of a function of (path, mtime, "
        "size) only; its size changes how often a stamp is hashed again, not the stamp",
    ("rotor_rub_sim/core/labels.py", 72, "core/NumberReplacer"):
        ("_plain's label.get('onset_time', 0.0) default: _plain is applied to the labels of "
         "core.faults.active_faults only, and each of them sets onset_time",
         ('label.get("onset_time", 1.0)', 'label.get("onset_time", -1.0)')),
    ("rotor_rub_sim/core/labels.py", 144, "core/ReplaceBreakWithContinue"):
        "labels_at's break -> continue: a timeline's changes are in time order "
        "(FaultTimeline appends them as it is asked, block after block), so every entry "
        "after the first t_change > t is later too and the loop assigns nothing more",
    ("rotor_rub_sim/core/frequency.py", 37, "core/ReplaceBinaryOperator_Add_Sub"):
        "fwd - bwd: bwd is 0 to round-off on every (isotropic) rotor of this package",
    ("rotor_rub_sim/bag/direct.py", 105, "core/ReplaceComparisonOperator_Eq_GtE"):
        ("slice_block's per-sample test 'shape[0] == n' as '>= n': no array field of a "
         "SampleBlock has more rows than samples (the simulator's recorded blocks have n "
         "rows in every untimed field, theta, speed and accel included; probes / accel of "
         "a hand-made block may be empty; concat_blocks keeps that), and publish_blocks, "
         "its caller, returns before slicing a block with no samples",
         "value.shape[0] >= n"),
    ("rotor_rub_sim/bag/direct.py", 347, "core/ReplaceFalseWithTrue"):
        ("record_run's settle advanced with record=True: the settle's block is returned and "
         "dropped, the state it leaves is the same (measured: the next 300 samples of the "
         "default at 550 rad/s equal in every field a bag carries; only the Poincare "
         "section, which no topic publishes, differs by 1 ulp)",
         "advance_in_pieces(sim, settle, record=True)"),
    ("rotor_rub_sim/bag/direct.py", 98, "core/ReplaceComparisonOperator_Eq_GtE"):
        ("slice_block's times[:, 0] if ndim >= 2 for == 2: the timed fields are poincare_t "
         "and keyphasor (1-D) and events (2-D); none has more dimensions",
         "times.ndim >= 2"),
    ("rotor_rub_sim/bag/analysis.py", 206, "core/NumberReplacer"):
        ("load_bag's empty speed table np.zeros((0, 5)) for (0, 4): without speed messages "
         "its columns 0-3 are read, each empty either way", "np.zeros((0, 5))"),
    ("rotor_rub_sim/bag/analysis.py", 209, "core/ReplaceComparisonOperator_Gt_GtE"):
        ("load_bag's gap test dt >= 1.5 periods for >: the samples of every bag this "
         "package writes (node + recorder, direct recording) are on the 1/fs grid (t = "
         "k / fs), so a step is a whole number of periods to round-off, never 1.5 of them",
         "dt >= GAP_FACTOR * period"),
    ("rotor_rub_sim/bag/segments.py", 133, "core/ReplaceBinaryOperator_Mul_Add"):
        ("the table's separator '|---' * (5 + 2 + len(DISCS)) for (5 + 2 * len(DISCS)): "
         "with the two discs 2 + 2 = 2 * 2", "(5 + 2 + len(DISCS))"),
    ("rotor_rub_sim/bag/analysis.py", 344, "core/ReplaceTrueWithFalse"):
        ("Cascade(frozen=False): nothing assigns to a Cascade (cascade() builds it, the "
         "figures read it), so the records behave the same", "@dataclass(frozen=False)"),
    ("rotor_rub_sim/bag/analysis.py", 244, "core/NumberReplacer"):
        ("classifier_config's noise_std default -1.0 for 0.0: any noise_std <= 0 means no "
         "noise floor (abs_tol 0.0) there", "noise_std: float = -1.0"),
    ("rotor_rub_sim/bag/direct.py", 349, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("record_run's lead_blocks <= 0 for == 0: lead_blocks = round(lead fs / B) with "
         "lead >= 0 (SpeedProfile refuses a negative lead), never negative",
         "lead_blocks <= 0"),
    ("rotor_rub_sim/bag/analysis.py", 386, "core/NumberReplacer"):
        ("windows_summary's disc_summary(n_lines=0) for 1: a window's row takes the motion "
         "label, the 1X and y peak to peak only, never the dominant lines",
         "n_lines= 0)"),
    ("rotor_rub_sim/bag/analysis.py", 194, "core/ReplaceComparisonOperator_Lt_LtE"):
        ("load_bag's force-to-probe alignment |t - tf| <= 1e-9 for < 1e-9: both topics carry "
         "the block's own sample times (the same floats), so a difference is 0 or at least "
         "a sample period, never 1e-9 exactly", "- tf) <= 1e-9)"),
    ("rotor_rub_sim/bag/analysis.py", 120, "core/ReplaceBinaryOperator_BitAnd_Mul"):
        ("BagRun.window's keyphasor mask (a) * (b) for (a) & (b): both are numpy bool "
         "arrays, and numpy's * of two bool arrays is their elementwise and, of dtype bool",
         "(self.keyphasor >= t0) * (self.keyphasor <= t1)"),
    **{("rotor_rub_sim/wire/messages.py", line, "core/NumberReplacer"):
       ("a template cache's lru_cache maxsize (64 or 8) one more or less: it decides how "
        "many (frame id, names) keep their compiled template, not the bytes a template "
        "makes", "@lru_cache(maxsize=")
       for line in (180, 248, 279, 299)},
    ("rotor_rub_sim/wire/messages.py", 261, "core/ReplaceComparisonOperator_GtE_Eq"):
        ("wrap_angle's 'wrapped >= TAU' as '== TAU': float(angle) % TAU is never above TAU "
         "(it reaches TAU itself only by rounding a tiny negative angle up), and NaN "
         "compares false either way", "if wrapped == TAU"),
    ("rotor_rub_sim/wire/messages.py", 338, "core/NumberReplacer"):
        ("_level's level[-1] for level[0] of a bytes level: DiagnosticStatus.level is one "
         "byte (rclpy's DiagnosticStatus.WARN is b'\\x01'), whose last byte is its first",
         "level = level[ -1]"),
    ("rotor_rub_sim/wire/messages.py", 142, "core/NumberReplacer"):
        ("pack_columns' row count from names[1] instead of names[0]: every column must have "
         "that one length, so the same column sets are refused and accepted, the packed "
         "array is the same; only which column an error blames differs when names[0] is "
         "the odd one (then the mutant names it, the original the next one); every block "
         "topic has >= 2 fields", "columns[names[ 1]]"),
    ("rotor_rub_sim/core/kernel.py", 93, "core/ReplaceComparisonOperator_NotEq_Gt"):
        ("_misalignment's 'p[1] > 0' for 'p[1] != 0': p[1] is the angular-misalignment "
         "flag, 1.0 or 0.0 (faults.misalignment.kernel_parameters builds it so)",
         "if p[1] > 0.0:"),
    ("rotor_rub_sim/core/kernel.py", 185, "core/NumberReplacer"):
        ("_hermite_first_root's bisection run 61 times instead of 60: after 60 halvings "
         "the bracket is < 2^-60 (9e-19) of a sub-step wide, so the 61st moves the root by "
         "less than that; its one use, ev_stop = pos + floor(s * size) (size <= 2^levels "
         "units), changes only if s * size lies within 2^-48 of a whole unit, and then "
         "only where the event search splits the step (the event itself is bisected to "
         "the finest unit either way)", "for _ in range( 61):"),
    ("rotor_rub_sim/core/kernel.py", 262, "core/NumberReplacer"):
        ("_largest_size's last line (the finest unit's table index) is never reached: the "
         "loop's last digit d = digits has base 16^0 = 1, so j = limit // 1 = limit >= 1 "
         "(every caller passes limit >= 1) returns inside the loop",
         "return np.int64(1), 1 + (digits - 1) * 16"),
    # kernel@held-out6
    ("rotor_rub_sim/core/kernel.py", 482, "core/ReplaceComparisonOperator_Gt_GtE"):
        ("'if n_mis >= 0' for 'n_mis > 0' inside 'if n_flt > 0': it differs only with the "
         "crack alone (n_mis = 0), where fc0 is the crack's first column ck; the two values "
         "it writes there (the coupling force of the all-zero mis_par: misalignment off "
         "leaves PARAM_LEN zeros) are overwritten before any read: f1[ck], f1[ck + 1] by "
         "the crack's f[ck], f[ck + 1] right below, fnew[ck], fnew[ck + 1] by the crack's "
         "2x2 solve at the top of every fixed-point iteration", "if n_mis >= 0:"),
    # kernel@main10 (the kernel of round 10's main: lines after its _dot helper)
    ("rotor_rub_sim/core/kernel.py", 480, "core/NumberReplacer"):
        ("'if n_flt > 1' for 'n_flt > 0': n_flt = n_mis + (2 if the crack is on) and n_mis "
         "is 0 or 2 (faults/inputs.py: misalignment takes two columns), so n_flt is 0, 2 "
         "or 4 and never 1", "if n_flt > 1:"),
    ("rotor_rub_sim/core/transducers.py", 147, "core/ReplaceComparisonOperator_Eq_Lt"):
        ("ProbeNoise.apply's 'len(probes) < 0' (never) for '== 0': an empty block then gets "
         "probes + normal(size=(0, 8)), an empty array again, and numpy's Generator draws "
         "nothing for a zero size (its state is unchanged: measured), so the later noise "
         "is the same", "len(probes) < 0:"),
    ("rotor_rub_sim/core/transducers.py", 274, "core/ReplaceComparisonOperator_Lt_LtE"):
        ("a dropout starts where the uniform draw is <= p_drop instead of < p_drop: the "
         "draws are doubles in [0, 1), equal to p_drop with probability ~2^-53 each, and "
         "_dropouts only looks at the probes with p_drop > 0", "<= self._p_drop, k0)"),
    ("rotor_rub_sim/core/transducers.py", 309, "core/ReplaceComparisonOperator_Gt_NotEq"):
        ("_dropouts' 'b != 0' for 'b > 0': b is a sample index from np.flatnonzero, >= 0",
         "if b != 0 else self._prev_raw[i]"),
    ("rotor_rub_sim/core/simulator.py", 484, "core/ReplaceBinaryOperator_BitOr_Add"):
        ("the divergence guard's '~finite + ~isfinite(u)' for '|': both are numpy bool "
         "arrays, and + of two bool arrays is the element-wise logical or",
         "bad = ~finite + ~np.isfinite(block.u).all(axis=1)"),
    ("rotor_rub_sim/core/runs.py", 95, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("advance_in_pieces' 'n_samples <= 0' for '== 0': a negative n_samples never gets "
         "there (sim.advance refuses it first with a ValueError), so <= 0 is == 0",
         "if n_samples <= 0 and progress is not None:"),
    ("rotor_rub_sim/core/blocks.py", 77, "core/NumberReplacer"):
        ("cat's parts[-1] for parts[0] under 'if len(parts) == 1': the one part is both",
         "return parts[ -1]"),
    ("rotor_rub_sim/signals/spectrum.py", 210, "core/NumberReplacer"):
        ("_window_lines' cut 'len(keep) > 15' for '> 16': it only picks the route of "
         "_window_gain. Summing the Dirichlet kernels of ALL the non-zero DFT lines is an "
         "identity for any window (W(d) = 1/N sum_k W_k D_N(d - k)), and the DTFT sum is "
         "the same W(d): a 16-line window (gaussian / kaiser at N = 16) gives both to 2e-16 "
         "(measured at d = 0, 0.3, 1.7, 4.2); the cut only saves time",
         "if len(keep) > 15:"),
    ("rotor_rub_sim/signals/classify.py", 330, "core/NumberReplacer"):
        ("dominant_lines(spec, n=1)[-1] for [0]: with n = 1 the list holds one line at most "
         "(peaks[...][:n]), so its first is its last",
         "dominant_lines(spec, n=1)[ -1]"),
    ("rotor_rub_sim/bag/info.py", 120, "core/NumberReplacer"):
        ("_channel_specs's FileScan(path, 0): the size of that scan is never read "
         "(take_summary reads the buffer; a file without a good summary gets scan_file's "
         "own scan, which measures the file), so any number there is the same",
         "scan = FileScan(Path(file), "),
    ("rotor_rub_sim/bag/segments.py", 136, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("segments_markdown's s['kind'] <= 'hold' for == 'hold': a segment's kind is "
         "'hold' or 'ramp' (signals.segments.SpeedSegment, the only maker of them), and "
         "'ramp' <= 'hold' is False ('r' > 'h'), so <= is ==",
         's["kind"] <= "hold" else'),
    # reference@held-out2
    ("rotor_rub_sim/core/reference.py", 92, "core/ReplaceUnaryOperator_USub_Not"):
        ("the crack's map T with T[1, 1] = not 1 = 0 for -1: the cracked stiffness k differs "
         "from the intact Ko in k[0, 0] only, so K_intact - T k T^T = (Ko - k)[0, 0] "
         "T[:, 0] T[:, 0]^T, which does not read T's second column (in floating point: the "
         "same to round-off of K)", "[-L, not 1]"),
    # bag_rest@seventh
    ("rotor_rub_sim/bag/segments.py", 145, "core/NumberReplacer"):
        ("the segments table's confidence default -1 for 0 where a hold's motion has no "
         "'confidence': every motion dict the analysis makes has one (disc_summary's, "
         "SEGMENTED), so the default is never read", "m.get('confidence', -1)"),
    # kernel@held-out8
    ("rotor_rub_sim/core/kernel.py", 595, "core/ReplaceComparisonOperator_NotEq_Gt"):
        ("the crossing test's in-contact flag 'cstate[j, 0] > 0.0' for '!= 0.0': the flag is "
         "only ever 0.0 or 1.0 (_switch_modes, the simulator's state set-up and resets, a "
         "restored state of those)", "cstate[j, 0] > 0.0):"),
    # kernel@held-out7
    ("rotor_rub_sim/core/kernel.py", 644, "core/ReplaceComparisonOperator_GtE_Eq"):
        ("the sample counter's 'step_counter == steps_per_sample' for '>=': the counter "
         "starts every call below steps_per_sample (0 at construction, and every call is "
         "whole samples: n_steps = k sps from step0 = (index - k0) sps, so it ends where it "
         "began; a captured state holds it between calls) and grows by 1, so it meets "
         "steps_per_sample exactly", "if step_counter[0] == steps_per_sample:"),
    ("rotor_rub_sim/core/kernel.py", 353, "core/NumberReplacer"):
        ("n_flt counting the crack as 1 column for 2: n_flt is read as n_flt > 0 (the same) "
         "and in mc = m - n_flt, which then takes one fault column into the contact "
         "columns' predictor loops (k < mc): that column (ck with the crack alone, fc0 "
         "beside a misalignment) is written again by its own fault branch (f1[ck] = f[ck], "
         "or _misalignment) before anything reads it", "n_flt = n_mis + ( 1 if crk_on"),
    ("rotor_rub_sim/core/kernel.py", 596, "core/NumberReplacer"):
        ("a crossing flagged 2 for 1: flags are only read as flags[j] == 0 (_event_hint, "
         "_switch_modes)", "flags[j] = 2"),
    # bag_rest@fifth
    ("rotor_rub_sim/bag/analysis.py", 360, "core/NumberReplacer"):
        ("cascade's window starts range(0, max(len - n + 1, -1)) for max(..., 0): range(0, "
         "e) is empty for every e <= 0, so a record shorter than a window has no window "
         "either way", "max(len(sig) - n + 1, -1)"),
    # round 11: the event log's room is a first allocation only (a call that fills it
    # is repeated with more: test_a_call_that_overflows_the_event_log_is_repeated...)
    ("rotor_rub_sim/core/simulator.py", 41, "core/NumberReplacer"):
        ("the event log's first room per turn and point 9 or 7 for 8: only how often a "
         "call is repeated changes (the test with no room at all gets the same blocks)",
         ("EVENT_ROOM_PER_TURN = 9", "EVENT_ROOM_PER_TURN = 7")),
    ("rotor_rub_sim/core/simulator.py", 42, "core/NumberReplacer"):
        ("the event log's first margin 65 or 63 for 64: only how often a call is repeated "
         "changes", ("EVENT_ROOM_MARGIN = 65", "EVENT_ROOM_MARGIN = 63")),
    ("rotor_rub_sim/core/simulator.py", 525, "core/*"):
        ("any change of the event log's first room that still allocates (an int >= 0: the "
         "others raise) with its 5 columns (the guard), e.g. n_rev + 5 or n_rev * 4 turns "
         "for n_rev + 4 (simulator@held-out9): only how often a call is repeated changes "
         "(the test with no room at all gets the same blocks)", "EVENT_ROOM_MARGIN, 5))"),
    # 484: the line in simulator@held-out8; 488: where it is now
    **{("rotor_rub_sim/core/simulator.py", line, "core/ReplaceBinaryOperator_BitOr_Pow"):
       ("the divergence time's mask ~(finite ** ~u_ok) (int8: -1 where both are non-finite, "
         "-2 elsewhere) for ~finite | ~u_ok; argmax finds the first sample where probes and "
         "u are both non-finite, which is the first non-finite sample: every recorded row "
         "(u and probes alike) is a dot product over the whole propagated state "
         "(rec = Crec z, kernel _dot), so one non-finite state entry makes every row "
         "non-finite at once (0 * inf is NaN); with u unrecorded (record='probes') u_ok is "
         "all True and both masks are ~finite. A call that ends non-finite ends on a "
         "recorded non-finite sample, so the mutant's all--2 case (argmax 0) never arises "
         "where the original had no bad sample",
         "bad = ~finite ** ~np.isfinite(block.u).all(axis=1)") for line in (484, 488)},
    # simulator@held-out8
    ("rotor_rub_sim/core/simulator.py", 273, "core/ReplaceBinaryOperator_Mul_Pow"):
        ("set_state's output buffer for _forces sized 3 ** P for 3 P (9 for 6 at the schema's "
         "P = 2): _forces reads o[3 j .. 3 j + 2] only (as the 4 P entry)",
         "np.zeros(3 ** len(self.points))"),
    ("rotor_rub_sim/core/simulator.py", 202, "core/ReplaceComparisonOperator_Eq_LtE"):
        ("the record DOF list's 'dofs.size <= 0' for '== 0': an array's size is never "
         "negative", "if dofs.size <= 0 or dofs.min() < 0"),
    # simulator@held-out7
    ("rotor_rub_sim/core/simulator.py", 221, "core/ReplaceBinaryOperator_Mul_Pow"):
        ("the x' output slots 2 ** P + j for 2 * P + j: the schema fixes P = 2 convex points "
         "(params.CONTAINERS), and 2 ** 2 == 2 * 2 (as the other 2 ** P entries)",
         "self.kpt_int[:, 3] = 2 ** P + np.arange(P)"),
    # simulator@held-out6
    ("rotor_rub_sim/core/simulator.py", 464, "core/ReplaceComparisonOperator_NotEq_Gt"):
        ("advance's fault-onset test 'active_at(k) > active' (a proper superset) for '!=': "
         "_active is set by _configure to the faults active at the sample index of the "
         "time, the index only grows inside advance (restore_state, the one other place that "
         "moves it, reconfigures itself on '!='), so at each kernel call the active set is "
         "the configured one or a proper superset of it, where both tests agree",
         "self._active_at(self.sample_index) > self._active:"),
    # simulator@held-out5
    ("rotor_rub_sim/core/simulator.py", 148, "core/ReplaceBinaryOperator_Mul_Add"):
        ("the input vector sized 2 + P + columns for 2 * P + columns: the schema fixes P = 2 "
         "convex points (params.CONTAINERS), and 2 + 2 == 2 * 2 (as the 2 ** P entry)",
         "np.zeros(2 + len(self.points) + self.faults.columns)"),
    ("rotor_rub_sim/core/simulator.py", 416, "core/NumberReplacer"):
        ("_new_segment's 'ramp_rate == -1.0 or gap == 0.0' for 'ramp_rate == 0.0 or ...': "
         "ramp_rate is validated >= 0, so the first test is never true; and whenever "
         "ramp_rate is 0 the gap is 0 too (set_speed without a ramp sets speed = target, the "
         "constructor both, restore_state a captured pair), so the 'gap == 0.0' half decides "
         "the same", "if self.ramp_rate == -1.0 or gap == 0.0:"),
    # simulator@held-out4
    ("rotor_rub_sim/core/simulator.py", 264, "core/NumberReplacer"):
        ("set_state's finiteness test of z[n:] for z[2 n:] (the angle states): z[n:2 n] is "
         "the v just set; for a finite v both tests are the same; for a non-finite v the "
         "state is not finite either way (the next advance raises DivergenceError) and the "
         "angle states are reset to (cos, sin) theta, which they equal to round-off",
         "np.isfinite(self.z[ 1 * n:])"),
    ("rotor_rub_sim/core/simulator.py", 241, "core/NumberReplacer"):
        ("_sync_fault_inputs' _fdot[mc:] = 1.0 for 0.0: the kernel reads fdot only for the "
         "contact columns k < mc (the force-rate predictor f + fdot tau, kernel.py); the "
         "fault columns' rate is only ever written (on each accepted step)",
         "self._fdot[mc:] = 1.0"),
    ("rotor_rub_sim/core/simulator.py", 269, "core/NumberReplacer"):
        ("set_state's f[:] = -1.0 for 0.0: every entry is written right after it (kernel "
         "_forces sets both contact columns of every point, 0 out of contact; the fault "
         "columns are faults.forces(z))", "self.f[:] = -1.0"),
    ("rotor_rub_sim/core/simulator.py", 560, "core/NumberReplacer"):
        ("the ramp-end snap's 'accel != -1.0' for 'accel != 0.0': a segment with an end "
         "(k_end not None) is a ramp, whose accel is never 0 (_new_segment), so the original "
         "test is always true; the mutant differs only for a last piece of exactly -1 rad/s^2, "
         "which then ends on the target to round-off and, unsnapped, takes a one-sample "
         "segment of the remaining round-off to it (as the 'accel > 0' entry): the same speeds",
         "and accel != -1.0 \\"),
}

# Keys judged on a line that has moved since, and the line the same text is on now (each
# moved entry carries a text guard, so it judges only that text there)
_MOVED = {**{("rotor_rub_sim/core/simulator.py", old): new for old, new in (
    (326, 388), (358, 388), (377, 407), (447, 505), (316, 346), (243, 273), (502, 560),
    (511, 569), (476, 534), (146, 150), (505, 506))},
    **{("rotor_rub_sim/core/reference.py", old): new for old, new in ((249, 250), (226, 227))},
    # round 10: kernel.py's lines after the _dot helper and the collapsed output loops
    **{("rotor_rub_sim/core/kernel.py", old): new for old, new in (
        (93, 104), (185, 196), (262, 273), (482, 484))}}
# round 11: simulator.py's lines below the event log's room constants and the kernel
# call that is repeated when the log overflows (applied after the moves above)
_MOVED_ROUND11 = {("rotor_rub_sim/core/simulator.py", old): new for old, new in (
    (146, 150), (148, 152), (150, 154), (202, 206), (221, 225), (241, 245), (243, 247),
    (264, 268), (269, 273), (273, 277), (316, 320), (326, 330), (346, 350), (358, 362),
    (377, 381), (388, 392), (407, 411), (416, 420), (447, 451), (464, 468), (476, 480),
    (484, 488), (502, 506), (505, 509), (506, 510), (511, 515), (534, 539), (560, 583),
    (569, 592))}


def _move(moves: dict) -> None:
    for (_mod, _old), _new in moves.items():
        for (_m, _line, _op), _why in list(EQUIVALENT.items()):
            if (_m, _line) == (_mod, _old):
                assert isinstance(_why, tuple), (_m, _line, _op)
                EQUIVALENT.setdefault((_m, _new, _op), _why)


_move(_MOVED)
_move(_MOVED_ROUND11)


def _scratch_copy() -> Path:
    """The tracked files of the checkout (with uncommitted edits) in a temp dir, with the
    checkout's numba cache: it is keyed on the jitted sources' text (core/jit_cache.py),
    so the copy loads the kernel instead of compiling it (1-3 min on the loaded machine;
    the reference group's baseline timed out on it), and a mutant of a jitted source
    still recompiles."""
    dst = Path(tempfile.mkdtemp(prefix="rrs_mutation_"))
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    cache = [str(p.relative_to(ROOT)) for pattern in ("*.nbi", "*.nbc")
             for p in (ROOT / "rotor_rub_sim").rglob(pattern)]
    for f in filter(None, files + cache):
        src = ROOT / f
        if src.is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)
    return dst


def _config(modules, command, timeout) -> str:
    mods = ", ".join(json.dumps(m) for m in modules)
    excl = ", ".join(json.dumps(e) for e in EXCLUDED)
    return (f'[cosmic-ray]\nmodule-path = [{mods}]\ntimeout = {timeout}\n'
            f'excluded-modules = []\ntest-command = {json.dumps(command)}\n\n'
            f'[cosmic-ray.distributor]\nname = "local"\n\n'
            f'[cosmic-ray.filters.operators-filter]\nexclude-operators = [{excl}]\n')


def _run(cmd, cwd, env, log):
    log.write(f"$ {' '.join(cmd)}\n")
    log.flush()
    return subprocess.run(cmd, cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT)


def _outcomes(db: Path) -> list[dict]:
    """One row per mutant: module, line, operator, occurrence, outcome, diff."""
    con = sqlite3.connect(db)
    rows = con.execute(
        "SELECT ms.module_path, ms.start_pos_row, ms.operator_name, ms.occurrence, "
        "wr.worker_outcome, wr.test_outcome, wr.diff "
        "FROM mutation_specs ms LEFT JOIN work_results wr ON ms.job_id = wr.job_id").fetchall()
    con.close()
    return [dict(module=r[0], line=r[1], operator=r[2], occurrence=r[3], worker=r[4],
                 test=r[5], diff=r[6]) for r in rows]


def _key(name: str, tag: str | None) -> str:
    """A result's name: the group, or ``group@tag`` for a further run of it (its own file)."""
    return f"{name}@{tag}" if tag else name


def run_group(name: str, timeout: float, sample: int | None, tag: str | None = None) -> dict:
    modules, command, extra = GROUPS[name]
    work = _scratch_copy()
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(extra)
    env["PYTHONPATH"] = str(work)
    env.setdefault("MPLBACKEND", "Agg")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    (work / "cr.toml").write_text(_config(modules, command, timeout))
    bindir = Path(PY).parent
    t0 = time.time()
    with open(work / "cr.log", "w") as log:
        _run([str(bindir / "cosmic-ray"), "init", "cr.toml", "cr.sqlite"], work, env, log)
        _run([str(bindir / "cr-filter-operators"), "cr.sqlite", "cr.toml"], work, env, log)
        population = _sample(work / "cr.sqlite", sample) if sample else None
        base = _run([str(bindir / "cosmic-ray"), "baseline", "cr.toml"], work, env, log)
        if base.returncode != 0:
            raise SystemExit(f"{name}: the tests fail unmutated; see {work / 'cr.log'}")
        _run([str(bindir / "cosmic-ray"), "exec", "cr.toml", "cr.sqlite"], work, env, log)
    wall = time.time() - t0
    rows = _outcomes(work / "cr.sqlite")
    result = summarise(_key(name, tag), rows, wall, command)
    result["population"] = population or result["mutants"]
    result["sampled"] = bool(population and population > result["mutants"])
    if result["sampled"]:
        result["score_95ci"] = _wilson(result["killed"], result["mutants"] - result["equivalent"])
    (RESULTS / f"mutation_{_key(name, tag)}.json").write_text(json.dumps(result, indent=1) + "\n")
    shutil.rmtree(work, ignore_errors=True)
    return result


def recheck_group(name: str, timeout: float, tag: str | None = None) -> dict:
    """Run each stored survivor of ``name`` (not judged equivalent) again, against the
    tests as they are now: its diff applied to a scratch copy, the group's tests run.
    Tests are only ever added, so the mutants already killed stay killed and the
    sample stays the same; the result counts who is killed now."""
    f = RESULTS / f"mutation_{_key(name, tag)}.json"
    d = _rescore(json.loads(f.read_text()))
    modules, command, extra = GROUPS[name]
    work = _scratch_copy()
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(extra)
    env["PYTHONPATH"] = str(work)
    env.setdefault("MPLBACKEND", "Agg")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    t0 = time.time()
    still, now_killed = [], []
    for row in d["survivors"]:
        diff = "\n".join(ln for ln in (row.get("diff") or "").splitlines()
                         if not ln.startswith("--- mutation diff")) + "\n"
        (work / "m.diff").write_text(diff)
        applied = subprocess.run(["patch", "-p1", "-s", "-i", "m.diff"], cwd=work,
                                 capture_output=True)
        saved = None
        if applied.returncode != 0:
            # difflib's diffs of a file's last line carry a phantom empty line that patch
            # refuses: put the one changed line in by hand if it is still that line
            old = [ln[1:] for ln in diff.splitlines() if ln.startswith("-")
                   and not ln.startswith("---") and ln[1:].strip()]
            new = [ln[1:] for ln in diff.splitlines() if ln.startswith("+")
                   and not ln.startswith("+++") and ln[1:].strip()]
            src = work / row["module"]
            text = src.read_text().split("\n")
            if len(old) == len(new) == 1 and text[row["line"] - 1] == old[0]:
                saved = src.read_text()
                text[row["line"] - 1] = new[0]
                src.write_text("\n".join(text))
            else:
                still.append(dict(row, recheck="diff no longer applies"))
                continue
        try:
            r = subprocess.run(command, shell=True, cwd=work, env=env, capture_output=True,
                               timeout=timeout)
            killed = r.returncode != 0
        except subprocess.TimeoutExpired:
            killed = True
        if saved is None:
            subprocess.run(["patch", "-p1", "-R", "-s", "-i", "m.diff"], cwd=work, check=True)
        else:
            (work / row["module"]).write_text(saved)
        (now_killed if killed else still).append(row)
    shutil.rmtree(work, ignore_errors=True)
    d["killed"] += len(now_killed)
    d["survived"] -= len(now_killed)
    d["survivors"] = still
    d.setdefault("rechecked_killed", []).extend(
        dict(module=r["module"], line=r["line"], operator=r["operator"]) for r in now_killed)
    d["recheck_s"] = round(d.get("recheck_s", 0.0) + time.time() - t0, 1)
    if command != d.get("tests"):
        d["recheck_tests"] = command      # the group's tests grew since the run
    d = _rescore(d)
    f.write_text(json.dumps(d, indent=1) + "\n")
    return d


def _sample(db: Path, n: int, seed: int = 14) -> None:
    """Keep a uniform random sample of ``n`` of the pending (not filtered) mutants: on a
    big module the score is then an estimate (the summary gives its 95 % interval). The
    seed is fixed but cosmic-ray names the mutants by random uuids (``init``), so each run
    draws a new sample: a further run (``--tag``) is an independent one."""
    import random
    con = sqlite3.connect(db)
    pending = [r[0] for r in con.execute(
        "SELECT job_id FROM mutation_specs WHERE job_id NOT IN "
        "(SELECT job_id FROM work_results) ORDER BY job_id")]
    if len(pending) > n:
        drop = sorted(set(pending) - set(random.Random(seed).sample(pending, n)))
        con.executemany("DELETE FROM mutation_specs WHERE job_id = ?", [(j,) for j in drop])
        con.executemany("DELETE FROM work_items WHERE job_id = ?", [(j,) for j in drop])
        con.commit()
    con.close()
    return len(pending)


def _unevaluated_bitor_lines(module: str) -> set[int]:
    """Lines of ``module`` (as in the checkout) whose every ``|`` is inside an annotation
    that Python never evaluates: any annotation under ``from __future__ import
    annotations`` (PEP 563), else a local variable annotation in a function (PEP 526)."""
    import ast
    try:
        tree = ast.parse((ROOT / module).read_text())
    except (OSError, SyntaxError):
        return set()
    future = any(isinstance(n, ast.ImportFrom) and n.module == "__future__"
                 and any(a.name == "annotations" for a in n.names) for n in tree.body)
    inert: set[int] = set()

    def mark(ann):
        for n in ast.walk(ann):
            if isinstance(n, ast.BinOp) and isinstance(n.op, ast.BitOr):
                inert.add(id(n))

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            func = isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if future and isinstance(child, ast.arg) and child.annotation is not None:
                mark(child.annotation)
            if future and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) \
                    and child.returns is not None:
                mark(child.returns)
            if isinstance(child, ast.AnnAssign) and (future or in_function):
                mark(child.annotation)
            visit(child, in_function or func)

    visit(tree, False)
    lines: dict[int, bool] = {}
    for n in ast.walk(tree):
        if isinstance(n, ast.BinOp) and isinstance(n.op, ast.BitOr):
            lines[n.lineno] = lines.get(n.lineno, True) and id(n) in inert
    return {line for line, all_inert in lines.items() if all_inert}


def _removed_line(diff: str | None) -> str | None:
    """The original text of the (single) line a mutant changed, from its diff."""
    removed = [ln[1:] for ln in (diff or "").splitlines()
               if ln.startswith("-") and not ln.startswith("---")]
    return removed[0] if len(removed) == 1 else None


def _added_line(diff: str | None) -> str:
    added = [ln[1:] for ln in (diff or "").splitlines()
             if ln.startswith("+") and not ln.startswith("+++")]
    return "\n".join(added)


def _why_equivalent(row: dict) -> str | None:
    for (module, line, pattern), why in EQUIVALENT.items():
        if (row["module"] == module and row["line"] == line
                and fnmatch.fnmatchcase(row["operator"], pattern)):
            if isinstance(why, tuple):       # (reason, text(s) the mutated line holds)
                why, must = why
                must = (must,) if isinstance(must, str) else must
                if not any(m in _added_line(row.get("diff")) for m in must):
                    continue
            return why
    if fnmatch.fnmatchcase(row["operator"], "core/ReplaceBinaryOperator_BitOr_*"):
        # judged on the checkout's source, on the line that still holds the mutated text
        # (where the code above it moved since the run: the nearest line equal to it)
        src = ROOT / row["module"]
        text = src.read_text().splitlines() if src.is_file() else []
        removed = _removed_line(row.get("diff"))
        at = [i + 1 for i, t in enumerate(text) if t == removed]
        if at:
            line = min(at, key=lambda i: abs(i - row["line"]))
            if line in _unevaluated_bitor_lines(row["module"]):
                return _ANNOTATION_RULE
    return None


def summarise(name: str, rows: list[dict], wall: float, command: str) -> dict:
    done = [r for r in rows if r["worker"] is not None]
    skipped = [r for r in done if r["worker"] == "SKIPPED"]
    tested = [r for r in done if r["worker"] != "SKIPPED"]
    survived = [r for r in tested if r["test"] == "SURVIVED"]
    equivalent = [r for r in survived if _why_equivalent(r)]
    real = [r for r in survived if r not in equivalent]
    killed = len(tested) - len(survived)
    scored = len(tested) - len(equivalent)
    return {
        "group": name, "tests": command, "mutants": len(tested),
        "filtered_out": len(skipped), "not_run": len(rows) - len(done),
        "killed": killed, "survived": len(survived), "equivalent": len(equivalent),
        "score": killed / scored if scored else None,
        "wall_s": round(wall, 1), "s_per_mutant": round(wall / max(len(tested), 1), 2),
        "survivors": [dict(module=r["module"], line=r["line"], operator=r["operator"],
                           diff=r["diff"]) for r in real],
        "equivalent_mutants": [dict(module=r["module"], line=r["line"], operator=r["operator"],
                                    why=_why_equivalent(r), diff=r["diff"])
                               for r in equivalent],
    }


def _wilson(k: int, n: int, z: float = 1.96) -> list[float]:
    """95 % Wilson interval of a proportion k / n."""
    if n == 0:
        return [0.0, 1.0]
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / (1 + z * z / n)
    return [round(c - h, 4), round(c + h, 4)]


def _rescore(d: dict) -> dict:
    """Re-judge a stored group's survivors against the current EQUIVALENT list."""
    rows = d["survivors"] + [dict(r, diff=r.get("diff")) for r in d["equivalent_mutants"]]
    equivalent = [r for r in rows if _why_equivalent(r)]
    d["survivors"] = [r for r in rows if not _why_equivalent(r)]
    d["equivalent_mutants"] = [dict(module=r["module"], line=r["line"], operator=r["operator"],
                                    why=_why_equivalent(r), diff=r.get("diff"))
                               for r in equivalent]
    d["equivalent"] = len(equivalent)
    scored = d["mutants"] - d["equivalent"]
    d["score"] = d["killed"] / scored if scored else None
    if d.get("sampled"):
        d["score_95ci"] = _wilson(d["killed"], scored)
    return d


def report_quiet() -> dict:
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()):
        return report()


def markdown_table(groups: dict) -> str:
    lines = ["| group | modules | population | mutants run | killed | survived (equivalent) "
             "| score | 95 % CI | wall time | command |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for g, d in groups.items():
        base, _, tag = g.partition("@")
        mods = ", ".join(f"`{m.replace('rotor_rub_sim/', '')}`" for m in GROUPS[base][0]) \
            if base in GROUPS else "(removed group)"
        opt = f"--tag {tag} " if tag else ""
        sampled = bool(d.get("score_95ci"))
        run = f"{d['mutants']} (random)" if sampled else f"{d['mutants']} (all)"
        score = "n/a" if d["score"] is None else f"{100 * d['score']:.1f} %"
        ci = (f"{100 * d['score_95ci'][0]:.0f}–{100 * d['score_95ci'][1]:.0f} %" if sampled
              else "exact (every mutant)")
        cmd = (f"`mutation.py --sample {d['mutants']} {opt}{base}`" if sampled
               else f"`mutation.py {opt}{base}`")
        recheck = ""
        if d.get("recheck_s"):
            recheck = f" + {d['recheck_s'] / 60:.1f} min recheck"
            cmd += f", then `--recheck {opt}{base}`"
        lines.append(f"| {g} | {mods} | {d['population']} | {run} | {d['killed']} | "
                     f"{d['survived']} ({d['equivalent']}) | {score} | {ci} | "
                     f"{d['wall_s'] / 60:.1f} min{recheck} | {cmd} |")
    return "\n".join(lines)


def report() -> dict:
    groups = {}
    for f in sorted(RESULTS.glob("mutation_*.json")):
        d = _rescore(json.loads(f.read_text()))
        f.write_text(json.dumps(d, indent=1) + "\n")
        groups[d["group"]] = {k: d.get(k) for k in (
            "population", "mutants", "killed", "survived", "equivalent", "score", "score_95ci",
            "wall_s", "s_per_mutant", "recheck_s")}
    (RESULTS / "mutation.json").write_text(json.dumps(groups, indent=1) + "\n")
    for g, d in groups.items():
        score = "n/a" if d["score"] is None else f"{100 * d['score']:.1f} %"
        of = f" of {d['population']}" if d.get("score_95ci") else ""
        ci = (f" (95 % CI {100 * d['score_95ci'][0]:.0f}-{100 * d['score_95ci'][1]:.0f} %)"
              if d.get("score_95ci") else "")
        print(f"{g:11s} {d['mutants']:4d}{of} mutants  {d['killed']:4d} killed  "
              f"{d['survived']:3d} survived ({d['equivalent']} equivalent)  score {score}{ci}  "
              f"{d['wall_s'] / 60:.1f} min")
    return groups


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("groups", nargs="*", help=f"groups to run, of {', '.join(GROUPS)}")
    ap.add_argument("--list", action="store_true", help="print the groups and exit")
    ap.add_argument("--report", action="store_true", help="summarise stored results")
    ap.add_argument("--markdown", action="store_true", help="with --report: a markdown table")
    ap.add_argument("--recheck", action="store_true",
                    help="run the stored survivors of the groups again against today's tests")
    ap.add_argument("--timeout", type=float, default=120.0, help="s per mutant (default 120)")
    ap.add_argument("--sample", type=int, default=None,
                    help="run a random sample of N mutants per group (a new one each run)")
    ap.add_argument("--tag", default=None,
                    help="store the run as group@TAG (a further sample beside the first)")
    a = ap.parse_args(argv)
    if a.list:
        for g, (mods, cmd, extra) in GROUPS.items():
            print(f"{g}: {' '.join(mods)}\n    {cmd}" + (f"\n    env {extra}" if extra else ""))
        return 0
    bad = [g for g in a.groups if g not in GROUPS]
    if bad:
        print(f"unknown group {bad[0]!r}: must be one of {', '.join(GROUPS)}", file=sys.stderr)
        return 2
    if not a.groups and not a.report:
        ap.print_usage()
        return 2
    if a.report and a.markdown:
        print(markdown_table(report_quiet()))
        return 0
    if a.recheck:
        for g in a.groups:
            r = recheck_group(g, a.timeout, a.tag)
            print(f"{g}: recheck: {len(r['rechecked_killed'])} of the survivors now killed, "
                  f"{r['survived']} survive", flush=True)
        report()
        return 0
    for g in a.groups:
        r = run_group(g, a.timeout, a.sample, a.tag)
        print(f"{g}: {r['killed']}/{r['mutants']} killed, {r['survived']} survived, "
              f"{r['wall_s'] / 60:.1f} min", flush=True)
    report()
    return 0


if __name__ == "__main__":
    sys.exit(main())
