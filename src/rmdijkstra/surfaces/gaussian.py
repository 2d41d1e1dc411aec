"""Sums of Gaussian peaks, the paper's terrain model, with the analytic gradient."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import _short, count_word
from ..errors import InvalidValueError
from .protocol import coordinates, real_array

__all__ = ["GaussianPeaks"]


class GaussianPeaks:
    """A sum of Gaussian peaks ``A * exp(-((x-x0)^2 + (y-y0)^2) / (2 sigma^2))``.

    Parameters
    ----------
    amplitudes : (p,) float
        Peak heights ``A`` (negative values make pits).
    centers : (p, 2) float
        Peak centres ``(x0, y0)``; for one peak, its ``(x0, y0)`` alone will do.
    sigmas : (p,) float or float
        Peak widths ``sigma`` > 0 (one value is used for every peak).

    Examples
    --------
    The paper's one-peak surface ``6 exp(-((x-5)^2 + (y-6)^2) / 5)``:

    >>> peak = GaussianPeaks([6.0], [(5.0, 6.0)], sigmas=np.sqrt(2.5))
    >>> float(peak.height(5.0, 6.0))
    6.0
    """

    def __init__(self, amplitudes: ArrayLike, centers: ArrayLike, sigmas: ArrayLike) -> None:
        # The checked arrays get their own names: the parameters keep what the caller gave, for the messages.
        amplitude_array = np.atleast_1d(real_array(amplitudes, "amplitudes")).copy()  # a copy: the caller's may change
        if amplitude_array.ndim != 1:
            raise InvalidValueError(
                f"amplitudes must be a flat list of numbers, one per peak, got {_short(amplitudes)} "
                f"of shape {amplitude_array.shape}"
            )
        peaks = amplitude_array.size
        center_array = real_array(centers, "centers").copy()
        if center_array.shape == (2,) and peaks == 1:
            center_array = center_array.reshape(1, 2)  # the one peak's (x0, y0)
        elif center_array.size == 0 and peaks == 0:
            center_array = center_array.reshape(0, 2)
        if center_array.shape != (peaks, 2):
            raise InvalidValueError(
                f"centers must have one (x0, y0) per amplitude: got {count_word(peaks, 'amplitude')} "
                f"and centers of shape {center_array.shape}: {_short(centers)}"
            )
        sigma_array = real_array(sigmas, "sigmas")
        if sigma_array.ndim > 1 or sigma_array.size not in (1, peaks):
            raise InvalidValueError(
                f"sigmas must be one width for every peak or one per amplitude ({peaks}), got "
                f"{_short(sigmas)} of shape {sigma_array.shape}"
            )
        sigma_array = np.broadcast_to(sigma_array, amplitude_array.shape).copy()
        for name, values in (("amplitudes", amplitude_array), ("centers", center_array), ("sigmas", sigma_array)):
            if not np.all(np.isfinite(values)):
                raise InvalidValueError(f"{name} must be finite, got {_short(values.tolist())}")
        if np.any(sigma_array <= 0):
            raise InvalidValueError(f"sigmas must be > 0, got {_short(sigma_array.tolist())}")
        self.amplitudes: np.ndarray = amplitude_array
        self.centers: np.ndarray = center_array
        self.sigmas: np.ndarray = sigma_array

    def __repr__(self) -> str:
        return (
            f"GaussianPeaks(amplitudes={self.amplitudes.tolist()}, "
            f"centers={self.centers.tolist()}, sigmas={self.sigmas.tolist()})"
        )

    def _terms(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-peak offsets and values, each of shape (p,) + S."""
        xa, ya, shape = coordinates(x, y)
        expand = (slice(None),) + (None,) * len(shape)
        dx = xa - self.centers[:, 0][expand]
        dy = ya - self.centers[:, 1][expand]
        inv_two_var = (0.5 / self.sigmas**2)[expand]
        values = self.amplitudes[expand] * np.exp(-(dx * dx + dy * dy) * inv_two_var)
        return dx, dy, values, inv_two_var

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Heights z(x, y).

        Parameters
        ----------
        x, y : (...) float
            Plane coordinates, broadcast to one shape S.

        Returns
        -------
        z : (...) float
            Shape S.
        """
        return self._terms(x, y)[2].sum(axis=0)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The analytic gradient.

        Parameters
        ----------
        x, y : (...) float
            Plane coordinates, broadcast to one shape S.

        Returns
        -------
        gx, gy : (...) float
            ``dz/dx`` and ``dz/dy``, shape S each.
        """
        dx, dy, values, inv_two_var = self._terms(x, y)
        factor = -2.0 * inv_two_var * values
        return (factor * dx).sum(axis=0), (factor * dy).sum(axis=0)

    def hessian(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The analytic second derivatives (used to refine geodesics).

        Parameters
        ----------
        x, y : (...) float
            Plane coordinates, broadcast to one shape S.

        Returns
        -------
        hxx, hxy, hyy : (...) float
            ``d2z/dx2``, ``d2z/dxdy`` and ``d2z/dy2``, shape S each.
        """
        dx, dy, values, inv_two_var = self._terms(x, y)
        c = 2.0 * inv_two_var  # 1 / sigma^2
        hxx = (values * (c * c * dx * dx - c)).sum(axis=0)
        hxy = (values * c * c * dx * dy).sum(axis=0)
        hyy = (values * (c * c * dy * dy - c)).sum(axis=0)
        return hxx, hxy, hyy
