"""Which notes an onset newly sounds, by what the strike adds to the sound, not by energy gain.

A tube that is still ringing when it is struck again (a re-strike), or a note struck a few tens of
milliseconds after another player's note (a collision or unison), is heard by what is *new*:

1. **Ringing subtraction.** Over the window before the onset (`ringing_s`, from just after the
   previous onset), the signal is fitted by least squares with one sinusoid (cosine and sine, so
   any phase) at every partial of every note of the instrument; that fit, continued past the
   onset, is the ringing a listener expects to keep hearing. The residual after the onset (up to
   `listen_s`, or just before the next onset) is the sound the onset added. A new strike's partials
   appear in it at full size whatever the phase at which they meet the old vibration, which is
   what an energy-gain test cannot see (E-049: a re-strike of a ringing tube measured a gain of
   2-4, about like a tube that only keeps ringing).
2. **Note pursuit.** The residual is explained note by note: the note whose partials (fitted at
   any phase) take the most energy out of it is the strike; its fit is removed and the next note
   is tried (up to `max_notes`, each at least `chord_ratio` of the first one's energy), so the
   leakage of one note into a neighbour's partial bands is explained away before the neighbour
   is considered.

A note is newly struck when its new energy is at least `min_new_ratio` of the energy it was
ringing with (the ringing's continuation is not exact: decay over the window, a partial slightly
off the instrument's ratios) and at least `min_snr` times what the clip's quietest window holds
in its partials (room noise, hum). Two strikes 20-40 ms apart are one onset to the onset
detector; the later one shows as a step in its note's new sound inside that onset's window
(`Step`, E-061). Limits: a strike whose attack falls in the ringing window of the next onset
(the onset detector kept only the later of two strikes of one tube) is fitted as ringing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.music.instrument import Instrument

GUARD_S = 0.003  # the windows stop this far from an onset (the attack's first samples)
LISTEN_DELAY_S = 0.005  # the residual is read from this long after the onset
MIN_RINGING_S = 0.03  # a shorter window before the onset fits no ringing (the whole sound after it counts as new)
MIN_LISTEN_S = 0.02  # an onset with less sound than this before the next one is not analysed
NYQUIST_MARGIN_HZ = 200.0  # partials this close to Nyquist are left out of the model
RINGING_OVER_FLOOR = 10.0  # a note rings when its fitted energy is this many times the quiet stretches'
STEP_MIN_S = 0.015  # a step (a second strike inside one onset's window) is looked for from this far into the window
STEP_GRID_S = 0.0025  # ... every this many seconds, up to half the window


@dataclass(frozen=True)
class NewNote:
    """A note an onset newly sounds."""

    index: int  # the instrument's note index
    energy: float  # the residual's energy in its partials over the listening window (sum of squares)
    new_ratio: float  # energy over the energy it was ringing with before the onset
    snr: float  # energy over what the clip's quietest window holds in its partials
    share: float  # energy over the residual's whole energy (0..1): how much of the new sound it explains
    onset_weight: float  # its energy in the first half of the window over the second half's
    was_ringing: bool  # the note rang before the onset (its ringing was continued and subtracted)
    step: Step | None = None  # where its new sound steps up inside the window (looked for where `new_notes` asks)


@dataclass(frozen=True)
class Step:
    """Where a note's new sound steps up inside one listening window: a strike the onset detector
    merged with the onset's own (two strikes 20-40 ms apart, E-061). Energies are rates (per
    sample) of the residual in the note's partials, fitted at any phase on each side."""

    at_s: float  # the step's time from the onset (s)
    ratio: float  # energy rate after the step over the rate before it (the largest over the grid)
    weight_after: float  # onset weight of the part after it: a strike decays (~1), a drifting continuation grows (< 0.6)


def _solve(basis: np.ndarray, x: np.ndarray, ridge: float) -> np.ndarray:
    """Least-squares coefficients of `x` (n,) on `basis` (n, m), Tikhonov-regularised relative to its mean diagonal."""
    gram = basis.T @ basis
    scale = ridge * np.trace(gram) / len(gram) + 1e-12
    return np.linalg.solve(gram + scale * np.eye(len(gram)), basis.T @ x)


class StrikeAnalyser:
    """New-note analysis of one clip (mono float audio at `sample_rate` Hz) on one instrument."""

    def __init__(
        self,
        audio: np.ndarray,
        sample_rate: int,
        instrument: Instrument,
        ringing_s: float,
        listen_s: float,
        ridge: float = 1e-3,
    ) -> None:
        self.y = np.asarray(audio, dtype=np.float64)
        self.sr = sample_rate
        self.ringing_s = ringing_s
        self.listen_s = listen_s
        self.ridge = ridge
        top = sample_rate / 2 - NYQUIST_MARGIN_HZ
        self.partials = [np.array([f0 * r for r in instrument.partial_ratios if f0 * r < top]) for f0 in instrument.fundamentals_hz]
        self.all_partials = np.concatenate(self.partials)
        edges = np.cumsum([0] + [len(p) for p in self.partials])
        m = len(self.all_partials)  # a note's columns of the all-partials basis: its cosines, then its sines
        self._columns = [np.r_[lo:hi, m + lo : m + hi] for lo, hi in zip(edges, edges[1:])]
        self.floor = self._floor_energy()

    def _basis(self, freqs: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(len(t), 2 len(freqs)): cosines then sines at `freqs` Hz, `t` seconds from the onset."""
        phase = 2 * np.pi * t[:, None] * freqs[None, :]
        return np.concatenate([np.cos(phase), np.sin(phase)], axis=1)

    def _note_bases(self, full: np.ndarray) -> list[np.ndarray]:
        """Each note's basis (`_basis` of its partials on the same times), cut from the
        all-partials basis `full`: the same values, the cosines and sines computed once a window."""
        return [np.ascontiguousarray(full[:, cols]) for cols in self._columns]

    @staticmethod
    def _note_energy(x: np.ndarray, basis: np.ndarray) -> float:
        """Energy of `x` (n,) in a note's partials (`basis`, from `_note_bases`), each at any phase."""
        fit = basis @ _solve(basis, x, 1e-9)
        return float(fit @ fit)

    @staticmethod
    def _explained(x: np.ndarray, t: np.ndarray, basis: np.ndarray) -> np.ndarray:
        """What of `x` the note of `basis` explains, each partial free to drift in amplitude and
        phase across the window (a linear term): a partial a little off the instrument's ratio,
        beating or decaying is removed whole, not left to leak into a neighbour's bands."""
        basis = np.concatenate([basis, basis * t[:, None]], axis=1)
        return basis @ _solve(basis, x, 1e-9)

    def _rate(self, x: np.ndarray, basis: np.ndarray) -> float:
        """Energy per sample of `x` (n,) in a note's partials (`basis` rows on the same samples)."""
        return self._note_energy(x, basis) / len(x)

    def _weight(self, x: np.ndarray, basis: np.ndarray) -> float:
        """Onset weight of `x`: the energy rate in its first half over its second half's."""
        half = len(x) // 2
        return self._rate(x[:half], basis[:half]) / (self._rate(x[half:], basis[half:]) + 1e-30)

    def _step(self, x: np.ndarray, basis: np.ndarray) -> Step | None:
        """The step of `x` (the window's residual) in the note of `basis` with the largest rate ratio,
        between `STEP_MIN_S` and half the window (a later one is the next onset's to hear); None
        where the window is too short to hold one."""
        n, lo = len(x), int(STEP_MIN_S * self.sr)
        grid = range(lo, n // 2 + 1, max(1, int(STEP_GRID_S * self.sr)))
        if n < 2 * lo or not grid:
            return None
        rates = [(self._rate(x[:k], basis[:k]), self._rate(x[k:], basis[k:]), k) for k in grid]
        before, after, k = max(rates, key=lambda r: r[1] / (r[0] + 1e-30))
        return Step((k + int(LISTEN_DELAY_S * self.sr)) / self.sr, after / (before + 1e-30), self._weight(x[k:], basis[k:]))

    def _floor_energy(self) -> np.ndarray:
        """Per note, the energy a listening window of the clip's quiet stretches holds in its
        partials (room noise, hum): the median over its three quietest windows."""
        n, hop = int(self.listen_s * self.sr), int(0.05 * self.sr)
        starts = sorted(range(0, max(1, len(self.y) - n + 1), hop), key=lambda k: float(np.mean(self.y[k : k + n] ** 2)))
        quiet = [self.y[k : k + n] for k in starts[:3]]
        energies = [
            [self._note_energy(w, b) for b in self._note_bases(self._basis(self.all_partials, np.arange(len(w)) / self.sr))] for w in quiet
        ]
        return np.array([np.median([e[k] for e in energies]) for k in range(len(self.partials))])

    def _ringing(
        self, onset: int, previous_s: float | None, t_listen: np.ndarray, listen_basis: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(the ringing's continuation over the listening window, per-note ringing energy over it);
        `listen_basis`: the all-partials basis on `t_listen`."""
        a = max(0, onset - int(self.ringing_s * self.sr), int((previous_s + GUARD_S) * self.sr) if previous_s is not None else 0)
        b = onset - int(GUARD_S * self.sr)
        if b - a < int(MIN_RINGING_S * self.sr):
            return np.zeros(len(t_listen)), np.zeros(len(self.partials))
        coef = _solve(self._basis(self.all_partials, (np.arange(a, b) - onset) / self.sr), self.y[a:b], self.ridge)
        cosines, sines = np.split(coef, 2)
        edges = np.cumsum([0] + [len(p) for p in self.partials])
        per_sample = np.array([((cosines[lo:hi] ** 2 + sines[lo:hi] ** 2) / 2).sum() for lo, hi in zip(edges, edges[1:])])
        # a note that rings no louder than the quiet stretches is noise the fit followed: it is not continued
        ringing = per_sample * len(t_listen) >= RINGING_OVER_FLOOR * self.floor
        keep = np.repeat(ringing, np.diff(edges))
        coef = coef * np.concatenate([keep, keep])
        return listen_basis @ coef, np.where(ringing, per_sample * len(t_listen), 0.0)

    def new_notes(
        self,
        onset_s: float,
        previous_s: float | None,
        next_s: float | None,
        max_notes: int,
        chord_ratio: float,
        step_below_weight: float = 0.0,
    ) -> list[NewNote]:
        """The notes the onset at `onset_s` newly sounds, best first (at most `max_notes`); the
        previous and next onsets (s) bound the windows. A note that was ringing and whose onset
        weight is below `step_below_weight` carries its `Step`."""
        onset = int(onset_s * self.sr)
        a, b = onset + int(LISTEN_DELAY_S * self.sr), onset + int(self.listen_s * self.sr)
        if next_s is not None:
            b = min(b, int((next_s - GUARD_S) * self.sr))
        b = min(b, len(self.y))
        if b - a < int(MIN_LISTEN_S * self.sr):
            return []
        t = (np.arange(a, b) - onset) / self.sr
        full = self._basis(self.all_partials, t)
        ringing, ringing_energy = self._ringing(onset, previous_s, t, full)
        residual = self.y[a:b] - ringing
        total = float(residual @ residual) + 1e-30
        out: list[NewNote] = []
        bases = self._note_bases(full)
        for _ in range(max_notes):
            energies = [self._note_energy(residual, b) for b in bases]
            best = int(np.argmax(energies))
            energy = energies[best]
            if out and energy < chord_ratio * out[0].energy:
                break
            explained = self._explained(residual, t, bases[best])
            half = len(t) // 2
            weight = float(explained[:half] @ explained[:half]) / (float(explained[half:] @ explained[half:]) + 1e-30)
            ringing = bool(ringing_energy[best] > 0)
            out.append(
                NewNote(
                    best,
                    energy,
                    energy / (ringing_energy[best] + 1e-30),
                    energy / (self.floor[best] + 1e-30),
                    min(1.0, energy / total),
                    weight,
                    ringing,
                    self._step(residual, bases[best]) if ringing and weight < step_below_weight else None,
                )
            )
            residual = residual - explained
        return out
