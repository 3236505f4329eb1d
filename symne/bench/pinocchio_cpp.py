"""Time Pinocchio's C++ against symne's generated C in one compiled program.

Pinocchio from Python pays for argument conversion on every call, as symne's
generated C does from Python; the fair contest is C++ against C with no
Python in between.  This module builds one program that holds both:

* a C++ part compiled against the Pinocchio headers of the ``pin`` wheel (its
  cmeel prefix; Eigen comes from ``cmeel-eigen``), which rebuilds the
  ``pinocchio.Model`` that :func:`symne.interop.pinocchio.to_pinocchio` made,
  from numbers Python writes (:func:`write_model`), and times
  ``computeCoriolisMatrix``, ``crba``, ``rnea`` and
  ``computeGeneralizedGravity``;
* a small C file of wrappers that call generated symne functions, compiled
  with the generated source as separate objects (so, as in
  :mod:`symne.bench.c_loop`, nothing of symne's is inlined into the loop).

Both sides run over the same precomputed states (read before timing starts),
in one process, interleaved: every repeat times every case once, so a noisy
neighbour on the shared machine slows both alike.  The program also prints
each case's output at a few check states, which the caller compares.

Two ways to build the Pinocchio part: ``"headers"`` (header-only, every
algorithm compiled here with ``-O3 -march=native``: Pinocchio at its best,
about a minute of compiling) and ``"library"`` (the wheel's precompiled
``libpinocchio_default``, as the Python bindings call it; a few seconds to
compile, which is what the tests use).
"""

from __future__ import annotations

import os
import shutil
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import cbuild
from ..errors import BuildError
from .c_loop import compiler
from .timing import Timing

__all__ = [
    "CXXFLAGS",
    "CFLAGS",
    "HarnessUnavailableError",
    "PinocchioPrefix",
    "SymneCase",
    "build_harness",
    "find_prefix",
    "run_harness",
    "write_model",
    "write_states",
]

#: Flags of both parts: the generated C is plain C99, so the same optimisation applies to it.
CXXFLAGS = ("-O3", "-march=native", "-DNDEBUG", "-std=c++17")
CFLAGS = ("-O3", "-march=native", "-DNDEBUG", "-std=c99")
#: The C++ flags against the precompiled library: its ABI (no -march=native; see build_pinocchio_object).
LIBRARY_CXXFLAGS = ("-O2", "-DNDEBUG", "-std=c++17")
# What Pinocchio's CMake target passes to its users (pinocchioTargets.cmake): its joint variant has
# more alternatives than Boost.MPL's default limit of 20.
_PINOCCHIO_DEFINES = (
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
)
#: Pinocchio's cases, in the order the harness numbers them (after the loop overhead, case 0).
PINOCCHIO_CASES = (
    "pinocchio computeCoriolisMatrix",
    "pinocchio C^T qd (computeCoriolisMatrix, then C^T qd)",
    "pinocchio crba",
    "pinocchio rnea",
    "pinocchio computeGeneralizedGravity",
)
OVERHEAD = "loop overhead"
_MODEL_MAGIC = "symne-pinocchio-model 1"
_JOINTS = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2, "JointModelPX": 3}
_JOINTS.update({"JointModelPY": 4, "JointModelPZ": 5})


class HarnessUnavailableError(BuildError):
    """No C++ compiler, no Pinocchio/Eigen headers, or the harness did not build or run; says which."""


@dataclass(frozen=True)
class SymneCase:
    """One generated C function to time: ``name(in_1, ..., in_k, out)``.

    ``inputs`` are among ``"q"``, ``"qd"``, ``"qdd"`` in argument order; ``size`` is the output
    length (``N`` or ``N * N``, row-major).
    """

    key: str
    name: str
    inputs: tuple[str, ...]
    size: int


@dataclass(frozen=True)
class PinocchioPrefix:
    """Where the ``pin`` wheel's headers and libraries are."""

    include: tuple[Path, ...]
    lib: Path


def cxx() -> str | None:
    """The C++ compiler (``$CXX``, else ``c++``/``g++``/``clang++`` on the PATH), or None."""
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return name
    return None


def find_prefix() -> PinocchioPrefix:
    """The include and library folders of the installed Pinocchio (the ``pin`` wheel's cmeel prefix).

    Eigen's headers are looked for in the same prefix (the ``cmeel-eigen`` wheel puts them there),
    then in ``/usr/include/eigen3``.

    Raises
    ------
    HarnessUnavailableError
        Pinocchio is not installed, or its C++ headers or Eigen's are missing.
    """
    try:
        import pinocchio
    except ImportError:
        raise HarnessUnavailableError("Pinocchio is not installed (pip install pin)") from None
    prefix = next((p for p in Path(pinocchio.__file__).resolve().parents if p.name == "cmeel.prefix"), None)
    if prefix is None or not (prefix / "include" / "pinocchio" / "config.hpp").is_file():
        raise HarnessUnavailableError(f"no Pinocchio C++ headers beside {pinocchio.__file__}")
    include = [prefix / "include"]
    eigen = next(
        (d for d in (prefix / "include" / "eigen3", Path("/usr/include/eigen3")) if (d / "Eigen").is_dir()),
        None,
    )
    if eigen is None:
        raise HarnessUnavailableError(
            "no Eigen headers (pip install cmeel-eigen, or apt-get install libeigen3-dev)"
        )
    include.append(eigen)
    return PinocchioPrefix(tuple(include), prefix / "lib")


def write_model(model, path: Path) -> None:
    """Write a ``pinocchio.Model`` of one-degree-of-freedom axis joints as numbers the harness reads.

    The harness rebuilds the model joint by joint (``addJoint`` with the same placement,
    ``appendBodyToJoint`` with the same inertia) and sets the same armature and gravity, so it times
    Pinocchio on exactly the model Python's Pinocchio has.  ``repr`` of each float: no digits lost.

    Raises
    ------
    HarnessUnavailableError
        A joint other than ``RX``/``RY``/``RZ``/``PX``/``PY``/``PZ``.
    """
    lines = [_MODEL_MAGIC, f"{model.njoints - 1} {model.nv}"]
    numbers = lambda values: " ".join(repr(float(v)) for v in np.asarray(values).ravel())  # noqa: E731
    g = model.gravity
    lines.append(numbers(np.concatenate([g.linear, g.angular])))
    lines.append(numbers(model.armature))
    for jid in range(1, model.njoints):
        kind = model.joints[jid].shortname()
        if kind not in _JOINTS:
            raise HarnessUnavailableError(f"joint {model.names[jid]}: the harness reads no {kind}")
        placement, inertia = model.jointPlacements[jid], model.inertias[jid]
        lines.append(
            f"{model.parents[jid]} {_JOINTS[kind]} "
            + numbers(placement.rotation)
            + " "
            + numbers(placement.translation)
            + f" {float(inertia.mass)!r} "
            + numbers(inertia.lever)
            + " "
            + numbers(inertia.inertia)
        )
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_states(path: Path, timing: list, check: list) -> None:
    """Write the timing and check states, each a ``(q, qd, qdd)`` triple, for the harness."""
    n = len(timing[0][0])
    lines = [f"{len(timing)} {len(check)} {n}"]
    for state in (*timing, *check):
        lines += [" ".join(repr(float(v)) for v in field) for field in state]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


_HARNESS = r"""// symne bench: Pinocchio C++ timing harness (written by symne.bench.pinocchio_cpp).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
int symne_case_count(void);
const char *symne_case_name(int k);
int symne_case_size(int k);
void symne_case_call(int k, const double *q, const double *qd, const double *qdd, double *out);
}

using Vec = Eigen::VectorXd;
static volatile double sink;

static pinocchio::Model read_model(const char *path) {
  std::ifstream in(path);
  std::string magic;
  std::getline(in, magic);
  if (magic != "@MAGIC@") throw std::runtime_error("not a symne model file");
  int joints, nv;
  in >> joints >> nv;
  pinocchio::Model model;
  Eigen::Matrix<double, 6, 1> g;
  for (int i = 0; i < 6; ++i) in >> g[i];
  model.gravity = pinocchio::Motion(g.head<3>(), g.tail<3>());
  Vec armature(nv);
  for (int i = 0; i < nv; ++i) in >> armature[i];
  for (int j = 1; j <= joints; ++j) {
    int parent, kind;
    Eigen::Matrix3d R, I;
    Eigen::Vector3d p, c;
    double mass;
    in >> parent >> kind;
    for (int r = 0; r < 3; ++r) for (int k = 0; k < 3; ++k) in >> R(r, k);
    for (int r = 0; r < 3; ++r) in >> p[r];
    in >> mass;
    for (int r = 0; r < 3; ++r) in >> c[r];
    for (int r = 0; r < 3; ++r) for (int k = 0; k < 3; ++k) in >> I(r, k);
    if (!in) throw std::runtime_error("model file ends early");
    pinocchio::SE3 placement(R, p);
    std::string name = "j" + std::to_string(j);
    pinocchio::JointIndex id;
    switch (kind) {
      case 0: id = model.addJoint(parent, pinocchio::JointModelRX(), placement, name); break;
      case 1: id = model.addJoint(parent, pinocchio::JointModelRY(), placement, name); break;
      case 2: id = model.addJoint(parent, pinocchio::JointModelRZ(), placement, name); break;
      case 3: id = model.addJoint(parent, pinocchio::JointModelPX(), placement, name); break;
      case 4: id = model.addJoint(parent, pinocchio::JointModelPY(), placement, name); break;
      case 5: id = model.addJoint(parent, pinocchio::JointModelPZ(), placement, name); break;
      default: throw std::runtime_error("unknown joint kind");
    }
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, c, I), pinocchio::SE3::Identity());
  }
  if (model.nv != nv) throw std::runtime_error("model file: nv does not match its joints");
  model.armature = armature;
  return model;
}

struct States {
  int timing = 0, check = 0, n = 0;
  std::vector<Vec> q, qd, qdd;  // timing states first, then check states
};

static States read_states(const char *path) {
  std::ifstream in(path);
  States s;
  in >> s.timing >> s.check >> s.n;
  for (int k = 0; k < s.timing + s.check; ++k) {
    for (std::vector<Vec> *field : {&s.q, &s.qd, &s.qdd}) {
      Vec v(s.n);
      for (int i = 0; i < s.n; ++i) in >> v[i];
      field->push_back(v);
    }
  }
  if (!in) throw std::runtime_error("states file ends early");
  return s;
}

static const int PINOCCHIO_CASES = 5;

struct Bench {
  const pinocchio::Model &model;
  pinocchio::Data data;
  const States &s;
  Vec tmp;
  std::vector<double> out;
  Bench(const pinocchio::Model &m, const States &st)
      : model(m), data(m), s(st), tmp(m.nv), out(std::max(1, m.nv * m.nv)) {}

  int cases() const { return 1 + PINOCCHIO_CASES + symne_case_count(); }
  std::string name(int k) const {
    static const char *names[] = {"@OVERHEAD@", @NAMES@};
    return k <= PINOCCHIO_CASES ? names[k] : symne_case_name(k - 1 - PINOCCHIO_CASES);
  }
  int size(int k) const {
    const int n = model.nv;
    static const int square[] = {0, 1, 0, 1, 0, 0};
    if (k == 0) return 1;
    return k <= PINOCCHIO_CASES ? (square[k] ? n * n : n) : symne_case_size(k - 1 - PINOCCHIO_CASES);
  }

  // One call at state row i; returns one output entry so the caller can sink it.
  double call(int k, int i) {
    const Vec &q = s.q[i], &v = s.qd[i], &a = s.qdd[i];
    switch (k) {
      case 0: return 0.0;
      case 1: return pinocchio::computeCoriolisMatrix(model, data, q, v)(0, 0);
      case 2:
        pinocchio::computeCoriolisMatrix(model, data, q, v);
        tmp.noalias() = data.C.transpose() * v;
        return tmp[0];
      case 3: return pinocchio::crba(model, data, q)(0, 0);
      case 4: return pinocchio::rnea(model, data, q, v, a)[0];
      case 5: return pinocchio::computeGeneralizedGravity(model, data, q)[0];
      default:
        symne_case_call(k - 1 - PINOCCHIO_CASES, q.data(), v.data(), a.data(), out.data());
        return out[0];
    }
  }

  // The full output of case k at state row i, row-major.
  std::vector<double> result(int k, int i) {
    call(k, i);
    const int n = model.nv;
    std::vector<double> r(size(k));
    Eigen::MatrixXd M;
    switch (k) {
      case 0: r[0] = 0.0; break;
      case 1: for (int a = 0; a < n; ++a) for (int b = 0; b < n; ++b) r[a * n + b] = data.C(a, b); break;
      case 2: for (int a = 0; a < n; ++a) r[a] = tmp[a]; break;
      case 3:  // crba fills the upper triangle
        M = data.M;
        M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
        for (int a = 0; a < n; ++a) for (int b = 0; b < n; ++b) r[a * n + b] = M(a, b);
        break;
      case 4: for (int a = 0; a < n; ++a) r[a] = data.tau[a]; break;
      case 5: for (int a = 0; a < n; ++a) r[a] = data.g[a]; break;
      default: std::copy(out.begin(), out.begin() + r.size(), r.begin());
    }
    return r;
  }

  double run(int k, long loops) {
    const int mask = s.timing - 1;
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < loops; ++i) sink = sink + call(k, (int)(i & mask));
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

int main(int argc, char **argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: harness MODEL STATES REPEAT MIN_TIME\n");
    return 2;
  }
  try {
    pinocchio::Model model = read_model(argv[1]);
    States states = read_states(argv[2]);
    if (states.n != model.nv || states.timing < 1 || (states.timing & (states.timing - 1)))
      throw std::runtime_error("states: wrong size, or the timing count is not a power of two");
    int repeat = std::atoi(argv[3]);
    double min_time = std::atof(argv[4]);
    Bench bench(model, states);
    const int cases = bench.cases();
    for (int k = 0; k < cases; ++k) {
      std::printf("case %d %d %s\n", k, bench.size(k), bench.name(k).c_str());
      for (int c = 0; c < states.check; ++c) {
        std::printf("check %d %d", k, c);
        for (double x : bench.result(k, states.timing + c)) std::printf(" %.17g", x);
        std::printf("\n");
      }
    }
    std::vector<long> loops(cases, 1);
    for (int k = 0; k < cases; ++k) {  // warm-up and autorange, 1-2-5 like timeit
      long &n = loops[k];
      for (;;) {
        if (bench.run(k, n) >= min_time) break;
        if (bench.run(k, 2 * n) >= min_time) { n *= 2; break; }
        if (bench.run(k, 5 * n) >= min_time) { n *= 5; break; }
        n *= 10;
      }
    }
    std::vector<std::vector<double>> times(cases);
    for (int r = 0; r < repeat; ++r)  // interleaved: each repeat times every case once
      for (int k = 0; k < cases; ++k) times[k].push_back(bench.run(k, loops[k]));
    for (int k = 0; k < cases; ++k) {
      std::printf("time %d %ld", k, loops[k]);
      for (double t : times[k]) std::printf(" %.9g", t);
      std::printf("\n");
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "harness: %s\n", e.what());
    return 1;
  }
  return 0;
}
"""


def harness_source() -> str:
    """The C++ program (robot-independent: the model and states are files it reads)."""
    names = ", ".join(f'"{n}"' for n in PINOCCHIO_CASES)
    return _HARNESS.replace("@MAGIC@", _MODEL_MAGIC).replace("@OVERHEAD@", OVERHEAD).replace("@NAMES@", names)


def cases_source(headers: tuple[str, ...], cases: list[SymneCase]) -> str:
    """The C wrappers ``symne_case_*`` the harness calls: one ``switch`` over the generated functions."""
    lines = ["/* symne bench: the generated functions the Pinocchio harness times. */", "#include <stddef.h>"]
    lines += [f'#include "{h}"' for h in headers]
    names = ", ".join(f'"{c.key}"' for c in cases) or "0"
    sizes = ", ".join(str(c.size) for c in cases) or "0"
    lines += [
        f"static const char *const names[] = {{{names}}};",
        f"static const int sizes[] = {{{sizes}}};",
        f"int symne_case_count(void) {{ return {len(cases)}; }}",
        "const char *symne_case_name(int k) { return names[k]; }",
        "int symne_case_size(int k) { return sizes[k]; }",
        "void symne_case_call(int k, const double *q, const double *qd, const double *qdd, double *out) {",
        "    (void)q; (void)qd; (void)qdd; (void)out;",
        "    switch (k) {",
    ]
    for k, c in enumerate(cases):
        lines.append(f"    case {k}: {c.name}({', '.join(c.inputs)}, out); break;")
    lines += ["    default: break;", "    }", "}"]
    return "\n".join(lines) + "\n"


def _run(command: list[str], timeout: float, what: str) -> None:
    """:func:`symne.cbuild.run_compiler`, its failure the harness's (the benchmark says so and goes on)."""
    try:
        cbuild.run_compiler(command, timeout, what)
    except cbuild.CBuildError as exc:
        raise HarnessUnavailableError(str(exc)) from None


def build_pinocchio_object(work: Path, mode: str = "headers", timeout: float = 1800.0) -> Path:
    """Compile the C++ part once (``mode`` ``"headers"`` or ``"library"``); reused while ``work`` lasts."""
    if mode not in ("headers", "library"):
        raise ValueError(f"mode: expected 'headers' or 'library', got {mode!r}")
    compiler_ = cxx()
    if compiler_ is None:
        raise HarnessUnavailableError("no C++ compiler found (set CXX, or install g++)")
    prefix = find_prefix()
    work.mkdir(parents=True, exist_ok=True)
    obj = work / f"pinocchio_harness_{mode}.o"
    if obj.is_file():
        return obj
    src = work / "pinocchio_harness.cpp"
    src.write_text(harness_source(), encoding="utf-8")
    defines = list(_PINOCCHIO_DEFINES)
    if mode == "library":
        defines.append("-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION")
    includes = [f"-I{d}" for d in prefix.include]
    # The library was built for plain x86-64: with -march=native Eigen would align its members for
    # AVX-512 here and not there, and the two halves of one Data would disagree (a crash).
    flags = CXXFLAGS if mode == "headers" else LIBRARY_CXXFLAGS
    tmp = obj.with_suffix(".o.tmp")
    _run(
        [compiler_, *flags, *defines, *includes, "-c", str(src), "-o", str(tmp)],
        timeout,
        f"the Pinocchio harness ({mode})",
    )
    tmp.replace(obj)
    return obj


def build_harness(
    work: Path,
    name: str,
    cases: list[SymneCase],
    sources: tuple[Path, ...] = (),
    headers: tuple[Path, ...] = (),
    mode: str = "headers",
    timeout: float = 1800.0,
    source_cflags: dict[Path, tuple[str, ...]] | None = None,
) -> Path:
    """Link the harness with ``cases`` from the generated C ``sources``; return the program's path.

    Each source is compiled with :data:`CFLAGS`, or with ``source_cflags[source]`` where given (for
    example :data:`symne.bench.c_loop.CFLAGS`, the C loop's own).

    Raises
    ------
    HarnessUnavailableError
        No C or C++ compiler, no headers, or a compile or link error.
    """
    cc, compiler_ = compiler(), cxx()
    if cc is None:
        raise HarnessUnavailableError("no C compiler found (set CC, or install gcc)")
    pin_obj = build_pinocchio_object(work, mode, timeout)
    prefix = find_prefix()
    folder = work / name
    folder.mkdir(parents=True, exist_ok=True)
    wrappers = folder / "symne_cases.c"
    wrappers.write_text(cases_source(tuple(h.name for h in headers), cases), encoding="utf-8")
    includes = [f"-I{d}" for d in dict.fromkeys(h.parent for h in headers)]
    objects = [str(pin_obj)]
    for src in sources:  # beside its source: a second harness of the same robot reuses it
        obj = src.with_suffix(".bench.o")
        if not obj.is_file():
            tmp = obj.with_suffix(".tmp")
            flags = (source_cflags or {}).get(src, CFLAGS)
            _run([cc, *flags, *includes, "-c", str(src), "-o", str(tmp)], timeout, src.name)
            tmp.replace(obj)
        objects.append(str(obj))
    obj = folder / "symne_cases.o"
    _run([cc, *CFLAGS, *includes, "-c", str(wrappers), "-o", str(obj)], timeout, "the wrappers")
    objects.append(str(obj))
    exe = folder / "harness"
    libs = [f"-L{prefix.lib}", "-lpinocchio_default", f"-Wl,-rpath,{prefix.lib}"] if mode == "library" else []
    _run([compiler_, *objects, "-o", str(exe), *libs, "-lm"], timeout, "the harness (linking)")
    return exe


@dataclass(frozen=True)
class HarnessResult:
    """One case: its timing (per call) and its outputs at the check states."""

    timing: Timing
    outputs: list[np.ndarray]


def run_harness(
    exe: Path, model_file: Path, states_file: Path, repeat: int = 7, min_time: float = 0.05, timeout=3600.0
) -> dict[str, HarnessResult]:
    """Run the harness; return ``{case name: HarnessResult}`` in the harness's order.

    ``timing.best`` is the minimum over the repeats of the time per call, ``timing.per_call`` the median.
    """
    argv = [str(exe), str(model_file), str(states_file), str(repeat), repr(float(min_time))]
    stdout = cbuild.run_program(argv, timeout, "the harness", HarnessUnavailableError)
    names: dict[int, str] = {}
    outputs: dict[int, list[np.ndarray]] = {}
    timings: dict[int, Timing] = {}
    for line in stdout.splitlines():
        kind, rest = line.split(" ", 1)
        if kind == "case":
            k, _size, name = rest.split(" ", 2)
            names[int(k)] = name
            outputs[int(k)] = []
        elif kind == "check":
            words = rest.split()
            outputs[int(words[0])].append(np.array([float(w) for w in words[2:]]))
        elif kind == "time":
            words = rest.split()
            loops = int(words[1])
            per_call = [float(w) / loops for w in words[2:]]
            timings[int(words[0])] = Timing(
                per_call=statistics.median(per_call),
                best=min(per_call),
                calls=loops * len(per_call),
                total=sum(float(w) for w in words[2:]),
            )
    if set(timings) != set(names):
        raise HarnessUnavailableError("the harness's output is incomplete")
    return {names[k]: HarnessResult(timings[k], outputs[k]) for k in sorted(names)}
