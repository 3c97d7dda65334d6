"""Free-motion model, normaliser and the deformation state Δs = s − f_free(a).

The paper (Sec. IV-C, V-C) learns, per actuator, how its sensors read when nothing touches it:
a small MLP with hidden layers of 5 and 3 tanh units, fitted on densely sampled free motion.
Here it is fitted with L-BFGS on analytic gradients (no autodiff library needed), and its
derivative ∂f/∂a, which the Deformation Jacobian subtracts on an actuator's own sensor rows, is
analytic too.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from funnels.files import atomic_write, npz_of_kind

FORMAT_VERSION = 1


class ModelFileError(ValueError):
    """A saved model that cannot be used: corrupt, another version, or fitted on another plant."""


class StaleFormatError(ModelFileError):
    """A file of ours in another format version: a cache entry is simply made again."""


@dataclass
class MLP:
    """y = W3·tanh(W2·tanh(W1·x̂ + b1) + b2) + b3 on standardised input x̂ and output, as numpy arrays."""

    weights: list[np.ndarray]
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray

    def __post_init__(self) -> None:
        """Folds the standardisation into the first and last layer: the per-tick path is three matmuls."""
        W = list(self.weights)
        W[0] = self.weights[0] / self.x_std[None, :]
        W[1] = self.weights[1] - W[0] @ self.x_mean
        W[-2] = self.weights[-2] * self.y_std[:, None]
        W[-1] = self.weights[-1] * self.y_std + self.y_mean
        self._folded = W

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """predict() for a single input vector, without the batch bookkeeping (the controller's hot path)."""
        W = self._folded
        h = x
        for layer in range(0, len(W) - 2, 2):
            h = np.tanh(W[layer] @ h + W[layer + 1])
        return W[-2] @ h + W[-1]

    @staticmethod
    def shapes(n_in: int, hidden: tuple[int, ...], n_out: int) -> list[tuple[int, ...]]:
        sizes = [n_in, *hidden, n_out]
        out: list[tuple[int, ...]] = []
        for a, b in itertools.pairwise(sizes):
            out += [(b, a), (b,)]
        return out

    def _forward(self, x_hat: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Standardised output and the hidden activations (for the gradients)."""
        activations = [x_hat]
        h = x_hat
        n_layers = len(self.weights) // 2
        for layer in range(n_layers):
            W, b = self.weights[2 * layer], self.weights[2 * layer + 1]
            z = h @ W.T + b
            h = np.tanh(z) if layer < n_layers - 1 else z
            activations.append(h)
        return h, activations

    def predict(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        y_hat, _ = self._forward((x - self.x_mean) / self.x_std)
        return y_hat * self.y_std + self.y_mean

    def derivative(self, x: np.ndarray) -> np.ndarray:
        """∂y/∂x at one input x: shape (n_out, n_in)."""
        _, acts = self._forward((np.atleast_2d(x) - self.x_mean) / self.x_std)
        n_layers = len(self.weights) // 2
        D = np.eye(self.weights[-2].shape[0])
        for layer in range(n_layers - 1, -1, -1):
            W = self.weights[2 * layer]
            D = D @ W
            if layer > 0:
                D = D * (1.0 - acts[layer][0] ** 2)
        return (self.y_std[:, None] * D) / self.x_std[None, :]

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray, hidden: tuple[int, ...] = (5, 3), seed: int = 0,
            restarts: int = 3, max_iter: int = 3000) -> MLP:
        """Least squares with L-BFGS from a few seeded starts; keeps the best.

        Outputs are standardised, but never by less than 1e-3 of the largest output's spread: a
        sensor that free motion hardly moves (a finger's twist) would otherwise be blown up to unit
        variance, its numerical noise would dominate the loss, and the fit of the others would
        suffer (the ring finger's vented corner was off by 8.5 % of its span, now 0.5 %).
        """
        x, y = np.atleast_2d(x), np.atleast_2d(y)
        x_mean, x_std = x.mean(0), np.maximum(x.std(0), 1e-12)
        y_mean, y_std = y.mean(0), np.maximum(y.std(0), 1e-3 * float(y.std(0).max()) + 1e-12)
        xh, yh = (x - x_mean) / x_std, (y - y_mean) / y_std
        shapes = cls.shapes(x.shape[1], hidden, y.shape[1])
        sizes = [int(np.prod(s)) for s in shapes]

        def unpack(theta: np.ndarray) -> list[np.ndarray]:
            parts, i = [], 0
            for shape, size in zip(shapes, sizes, strict=True):
                parts.append(theta[i : i + size].reshape(shape))
                i += size
            return parts

        def loss_and_grad(theta: np.ndarray) -> tuple[float, np.ndarray]:
            net = cls(unpack(theta), x_mean, x_std, y_mean, y_std)
            out, acts = net._forward(xh)
            residual = out - yh
            n = len(xh)
            loss = 0.5 * float(np.sum(residual**2)) / n
            grads: list[np.ndarray] = []
            delta = residual / n
            n_layers = len(shapes) // 2
            for layer in range(n_layers - 1, -1, -1):
                W = net.weights[2 * layer]
                grads = [delta.T @ acts[layer], delta.sum(0), *grads]
                if layer > 0:
                    delta = (delta @ W) * (1.0 - acts[layer] ** 2)
            return loss, np.concatenate([g.ravel() for g in grads])

        rng = np.random.default_rng(seed)
        best = None
        for _ in range(restarts):
            theta0 = np.concatenate([rng.normal(0.0, 1.0 / np.sqrt(s[-1]), s).ravel() for s in shapes])
            result = minimize(loss_and_grad, theta0, jac=True, method="L-BFGS-B",
                              options={"maxiter": max_iter, "gtol": 1e-10, "ftol": 1e-14})
            if best is None or result.fun < best.fun:
                best = result
        assert best is not None
        return cls(unpack(best.x), x_mean, x_std, y_mean, y_std)


@dataclass(frozen=True)
class FreeGroup:
    """Actuators whose free motion moves these sensors (a finger's two chambers and its strains)."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]


MODEL_KIND = "free_motion_model"  # the `kind` array of a cached free-motion model

@dataclass
class FreeMotionModel:
    """f_free for the whole sensor vector: one MLP per group; ungrouped sensors are constants."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]
    groups: list[FreeGroup]
    nets: list[MLP]
    constants: np.ndarray  # value of every sensor that no group predicts
    fingerprint: str
    sample_range: tuple[np.ndarray, np.ndarray] | None = None  # each sensor's min and max over the calibration
    _index: list[tuple[list[int], list[int]]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        self._index = [([self.actuators.index(a) for a in g.actuators], [self.sensors.index(s) for s in g.sensors])
                       for g in self.groups]

    def predict(self, a: np.ndarray) -> np.ndarray:
        s = self.constants.copy()
        for net, (cols, rows) in zip(self.nets, self._index, strict=True):
            s[rows] = net.predict_one(a[cols])
        return s

    def jacobian(self, a: np.ndarray) -> np.ndarray:
        """∂f/∂a, (n_sensors, n_actuators), non-zero only on each actuator's own sensor rows."""
        J = np.zeros((len(self.sensors), len(self.actuators)))
        for net, (cols, rows) in zip(self.nets, self._index, strict=True):
            J[np.ix_(rows, cols)] = net.derivative(a[cols])
        return J

    def deformation(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Δs = s − f_free(a): what contact did to the hand."""
        return s - self.predict(a)

    # -------------------------------------------------------------- persistence
    def save(self, path: str | Path) -> None:
        arrays: dict[str, np.ndarray] = {
            "version": np.array(FORMAT_VERSION), "kind": np.array(MODEL_KIND),
            "fingerprint": np.array(self.fingerprint), "actuators": np.array(self.actuators),
            "sensors": np.array(self.sensors), "constants": self.constants,
            **({"sample_lo": self.sample_range[0], "sample_hi": self.sample_range[1]} if self.sample_range else {}),
            "n_groups": np.array(len(self.groups)),
        }
        for g, (group, net) in enumerate(zip(self.groups, self.nets, strict=True)):
            arrays[f"g{g}_actuators"] = np.array(group.actuators)
            arrays[f"g{g}_sensors"] = np.array(group.sensors)
            arrays[f"g{g}_n_weights"] = np.array(len(net.weights))
            for k, w in enumerate(net.weights):
                arrays[f"g{g}_w{k}"] = w
            for name in ("x_mean", "x_std", "y_mean", "y_std"):
                arrays[f"g{g}_{name}"] = getattr(net, name)
        atomic_savez(path, arrays, what="free-motion model")

    @classmethod
    def load(cls, path: str | Path, fingerprint: str | None = None) -> FreeMotionModel:
        """Loads and checks a model; `fingerprint` refuses a model fitted on another plant."""
        remedy = "delete it and the next run calibrates again"
        check = FileCheck(path, read_npz(path, MODEL_KIND, remedy), "free-motion model", remedy)
        model_print = check.text("fingerprint")
        if fingerprint is not None and model_print != fingerprint:
            raise ModelFileError(f"{path}: free-motion model was fitted on plant {model_print}, "
                                 f"this plant is {fingerprint}: recalibrate")
        actuators, sensors = check.names("actuators"), check.names("sensors")
        n_s = len(sensors)
        groups, nets = [], []
        for g in range(check.integer("n_groups", 0, 100)):
            group = FreeGroup(check.names(f"g{g}_actuators"), check.names(f"g{g}_sensors"))
            if not set(group.actuators) <= set(actuators) or not set(group.sensors) <= set(sensors):
                raise check.fail(f"group {g} names actuators or sensors the model does not have")
            n_in, n_out = len(group.actuators), len(group.sensors)
            n_weights = check.integer(f"g{g}_n_weights", 2, 40)
            if n_weights % 2:
                raise check.fail(f"g{g}_n_weights must be even (a weight and a bias per layer)")
            weights, width = [], n_in
            for k in range(0, n_weights, 2):
                rows = (check.get(f"g{g}_w{k}").shape or (0,))[0] if k < n_weights - 2 else n_out
                weights.append(check.numbers(f"g{g}_w{k}", (rows, width)))
                weights.append(check.numbers(f"g{g}_w{k + 1}", (rows,)))
                width = rows
            nets.append(MLP(weights, check.numbers(f"g{g}_x_mean", (n_in,)),
                            check.numbers(f"g{g}_x_std", (n_in,), positive=True),
                            check.numbers(f"g{g}_y_mean", (n_out,)),
                            check.numbers(f"g{g}_y_std", (n_out,), positive=True)))
            groups.append(group)
        sample_range = None
        if "sample_lo" in check.arrays:
            sample_range = (check.numbers("sample_lo", (n_s,)), check.numbers("sample_hi", (n_s,)))
        return cls(actuators, sensors, groups, nets, check.numbers("constants", (n_s,)), model_print, sample_range)


@dataclass
class AnalyticFreeModel:
    """f_free given as functions (an analytic plant's): the same interface as FreeMotionModel."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]
    f: Callable[[np.ndarray], np.ndarray]
    df: Callable[[np.ndarray], np.ndarray]
    fingerprint: str = "analytic"

    def predict(self, a: np.ndarray) -> np.ndarray:
        return np.asarray(self.f(a), float)

    def jacobian(self, a: np.ndarray) -> np.ndarray:
        return np.asarray(self.df(a), float)

    def deformation(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return s - self.predict(a)


def fit_free_model(actuators: tuple[str, ...], sensors: tuple[str, ...], groups: list[FreeGroup],
                   samples: dict[FreeGroup, tuple[np.ndarray, np.ndarray]], fingerprint: str,
                   hidden: tuple[int, ...] = (5, 3), seed: int = 0) -> FreeMotionModel:
    """Fits one MLP per group on its (actuation, full sensor vector) samples."""
    nets = []
    constants = None
    for group in groups:
        a, s = samples[group]
        cols = [actuators.index(n) for n in group.actuators]
        rows = [sensors.index(n) for n in group.sensors]
        nets.append(MLP.fit(a[:, cols], s[:, rows], hidden, seed))
        constants = s[0] if constants is None else constants
    readings = np.vstack([s for _, s in samples.values()]) if samples else np.zeros((1, len(sensors)))
    return FreeMotionModel(actuators, sensors, groups, nets,
                           np.zeros(len(sensors)) if constants is None else constants.copy(), fingerprint,
                           (readings.min(0), readings.max(0)))


@dataclass
class Normaliser:
    """Per-dimension min/max scaling (the paper: "empirically determined minimum and maximum").

    Absolute readings map to (s − lo)/(hi − lo); differences (Δs, Jacobian rows) only scale.
    Spans below `min_span` are widened to it so a channel that barely moved is not blown up.
    """

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def from_data(cls, *arrays: np.ndarray, min_span: float | np.ndarray = 1e-6) -> Normaliser:
        data = np.vstack([np.atleast_2d(a) for a in arrays])
        lo, hi = data.min(0), data.max(0)
        widen = np.maximum(np.asarray(min_span) - (hi - lo), 0.0) / 2
        return cls(lo - widen, hi + widen)

    @classmethod
    def empirical(cls, sample_range: tuple[np.ndarray, np.ndarray], readings: list[np.ndarray],
                  fallback_span: np.ndarray, min_fraction: float = 0.5) -> tuple[Normaliser, np.ndarray]:
        """The paper's "empirically determined minimum and maximum values": each sensor's range over
        the calibration samples and the given readings (a demonstration's). A sensor whose range is
        under `min_fraction` of `fallback_span` (a twist that free motion never moves) gets the
        fallback span about its range's centre. Returns the normaliser and which sensors fell back."""
        lo, hi = (np.array(v, float) for v in sample_range)
        if readings:
            data = np.vstack(readings)
            lo, hi = np.minimum(lo, data.min(0)), np.maximum(hi, data.max(0))
        fallback = (hi - lo) < min_fraction * fallback_span
        centre = (lo + hi) / 2
        lo = np.where(fallback, centre - fallback_span / 2, lo)
        hi = np.where(fallback, centre + fallback_span / 2, hi)
        return cls(lo, hi), fallback

    @property
    def span(self) -> np.ndarray:
        return self.hi - self.lo

    def absolute(self, s: np.ndarray) -> np.ndarray:
        return (s - self.lo) / self.span

    def difference(self, ds: np.ndarray) -> np.ndarray:
        """Scales a difference of readings (Δs, or a Jacobian's rows) to normalised units."""
        ds = np.asarray(ds)
        return ds / (self.span if ds.ndim == 1 else self.span[:, None])


def atomic_savez(path: str | Path, arrays: dict[str, np.ndarray], what: str | None = None) -> None:
    """np.savez to a temporary file beside `path`, then rename: never a half-written file. With `what`, a file
    already there is replaced only if it is an archive of the same `kind` (else ForeignFileError)."""
    ours = npz_of_kind(str(arrays["kind"])) if what is not None else None
    atomic_write(path, lambda f: np.savez(f, **arrays), ours, what or "file")


MAX_NPZ_BYTES = 256_000_000  # a memory of 10 000 tuples is about 35 MB; a crafted archive may unpack to any size


def read_npz(path: str | Path, kind: str, remedy: str = "") -> dict[str, np.ndarray]:
    """Reads a versioned .npz of ours fully into memory, or raises ModelFileError saying why (and
    `remedy`, what the user can do about it)."""
    tail = f"; {remedy}" if remedy else ""
    try:
        with np.load(path, allow_pickle=False) as data:
            declared = sum(member.file_size for member in data.zip.infolist())  # what reading would unpack
            if declared > MAX_NPZ_BYTES:
                raise ModelFileError(f"{path}: unpacks to {declared / 1e6:.0f} MB, more than any {kind} file "
                                     f"({MAX_NPZ_BYTES / 1e6:.0f} MB at most){tail}")
            arrays = {k: data[k] for k in data.files}
    except (FileNotFoundError, ModelFileError):
        raise
    except Exception as error:  # zipfile.BadZipFile, EOFError, ValueError, OSError ...
        raise ModelFileError(f"{path}: not a readable {kind} file ({type(error).__name__}: {error}){tail}") from None
    if "kind" not in arrays or arrays["kind"].shape != () or str(arrays["kind"]) != kind:
        raise ModelFileError(f"{path}: not a {kind} file{tail}")
    version = arrays.get("version")
    if version is None or version.shape != () or version.dtype.kind not in "iu":
        raise ModelFileError(f"{path}: {kind} format version must be an integer, not {version!r}{tail}")
    if int(version) != FORMAT_VERSION:
        raise StaleFormatError(f"{path}: {kind} format version {int(version)}, expected {FORMAT_VERSION}{tail}")
    return arrays


class FileCheck:
    """Checks the arrays of one of our .npz files before anything uses them: a crafted or damaged
    file is refused at load, naming the file, the array and what to do, never at the first lookup."""

    def __init__(self, path: str | Path, arrays: dict[str, np.ndarray], what: str, remedy: str):
        self.path, self.arrays, self.what, self.remedy = path, arrays, what, remedy

    def fail(self, problem: str) -> ModelFileError:
        return ModelFileError(f"{self.path}: {self.what}: {problem}; {self.remedy}")

    def get(self, key: str) -> np.ndarray:
        if key not in self.arrays:
            raise self.fail(f"lacks the array {key!r}")
        return self.arrays[key]

    def names(self, key: str, length: int | None = None) -> tuple[str, ...]:
        value = self.get(key)
        if value.ndim != 1 or (value.size and value.dtype.kind != "U"):
            raise self.fail(f"{key} must be a list of names, not {value.dtype} of shape {value.shape}")
        if length is not None and len(value) != length:
            raise self.fail(f"{key} has {len(value)} names, expected {length}")
        return tuple(str(v) for v in value.tolist())

    def text(self, key: str) -> str:
        value = self.get(key)
        if value.shape != () or value.dtype.kind != "U":
            raise self.fail(f"{key} must be a string")
        return str(value)

    def integer(self, key: str, low: int = 0, high: int = 1000) -> int:
        value = self.get(key)
        if value.shape != () or value.dtype.kind not in "iu" or not low <= int(value) <= high:
            raise self.fail(f"{key} must be an integer from {low} to {high}, not {value!r}")
        return int(value)

    def numbers(self, key: str, shape: tuple[int, ...], positive: bool = False) -> np.ndarray:
        value = self.get(key)
        if value.dtype.kind not in "iuf" or value.shape != shape:
            raise self.fail(f"{key} must be numbers of shape {shape}, not {value.dtype} of shape {value.shape}")
        if not np.all(np.isfinite(value)):
            raise self.fail(f"{key} holds non-finite values (NaN or infinity)")
        if positive and not np.all(value > 0):
            raise self.fail(f"{key} must be positive everywhere")
        return value.astype(float)
