r"""Shape descriptors of a tissue region given as shapely polygons (holes included).

The region is a list of :class:`shapely.Polygon` (one per component, each with its
holes). :func:`describe` gives

- ``area`` and ``perimeter`` (every boundary, holes included) and the isoperimetric
  ratio :math:`4\pi A/P^2` (1 for a disc, smaller for any other shape);
- ``aspect``: :math:`\sqrt{\lambda_{\max}/\lambda_{\min}}` of the second central moments
  of the largest component, holes taken out (a/b for an ellipse with semi-axes a >= b, 1
  for a disc or a square): the shape of the main body, not the spread of separate
  components (two discs apart are two round components, not one elongated shape);
- ``lobes``: the number of prominent local maxima of the distance r(s) from the centroid
  of the largest component to its outer boundary, taken as a function of arc length s
  (so that a front that is not star-shaped still has one value per point):
  :data:`SAMPLES` points equally spaced in arc length, low-passed to Fourier modes
  :math:`|n| \le` :data:`MAX_MODE`, maxima whose prominence is at least
  :data:`PROMINENCE` times the mean of r. A disc has 0, an ellipse 2, a four-lobed
  flower 4;
- ``mode`` and ``mode_amplitude``: the dominant Fourier mode :math:`n \ge 2` of that same
  r(s) and its amplitude :math:`2|\hat r_n|/\hat r_0` relative to the mean radius;
- ``components`` and ``holes``, leaving out specks smaller than :data:`SPECK` times the
  region's area (a few cells of a phase field left behind by a pinch).
"""

from dataclasses import asdict, dataclass

import numpy as np
import shapely
from scipy.signal import find_peaks
from shapely.geometry.polygon import orient

__all__ = ["Shape", "describe", "SAMPLES", "MAX_MODE", "PROMINENCE", "MODE_FLOOR", "SPECK"]

#: Points of r(s) along the outer boundary of the largest component.
SAMPLES = 256
#: Fourier modes kept before the maxima of r(s) are counted: the raster's staircase and
#: the polygon's vertices are finer than any lobe.
MAX_MODE = 12
#: A maximum of r(s) counts as a lobe when it rises this much (relative to the mean of r)
#: above the lower of the two minima around it.
PROMINENCE = 0.05
#: A dominant mode below this relative amplitude is reported as mode 0 (none).
MODE_FLOOR = 0.005
#: Components and holes smaller than this fraction of the region's area are not counted.
SPECK = 1e-3


@dataclass(frozen=True)
class Shape:
    """The descriptors of one region (see the module's docstring); ``nan`` (and 0 counts)
    for an empty region."""

    area: float
    perimeter: float
    isoperimetric: float
    aspect: float
    lobes: int
    mode: int
    mode_amplitude: float
    components: int
    holes: int

    def as_dict(self):
        """The descriptors by name."""
        return asdict(self)


EMPTY = Shape(0.0, 0.0, float("nan"), float("nan"), 0, 0, float("nan"), 0, 0)


def _ring_moments(coords):
    """Signed area, first and second moments of the polygon ring ``coords`` (Green's
    theorem; positive for a counter-clockwise ring)."""
    x, y = coords[:-1, 0], coords[:-1, 1]
    x1, y1 = coords[1:, 0], coords[1:, 1]
    cross = x * y1 - x1 * y
    area = cross.sum() / 2
    mx = ((x + x1) * cross).sum() / 6
    my = ((y + y1) * cross).sum() / 6
    mxx = ((x * x + x * x1 + x1 * x1) * cross).sum() / 12
    myy = ((y * y + y * y1 + y1 * y1) * cross).sum() / 12
    mxy = ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * cross).sum() / 24
    return np.array([area, mx, my, mxx, myy, mxy])


def _aspect(polygons):
    total = np.zeros(6)
    for polygon in polygons:
        polygon = orient(polygon, 1.0)  # exterior counter-clockwise, holes clockwise
        for ring in (polygon.exterior, *polygon.interiors):
            total += _ring_moments(np.asarray(ring.coords))
    area, mx, my, mxx, myy, mxy = total
    cx, cy = mx / area, my / area
    cov = np.array([[mxx / area - cx * cx, mxy / area - cx * cy],
                    [mxy / area - cx * cy, myy / area - cy * cy]])
    low, high = np.linalg.eigvalsh(cov)
    return float(np.sqrt(high / low)) if low > 0 else float("inf")


def radius_of_arc_length(polygon, samples=SAMPLES):
    """r(s): distance from the polygon's centroid to ``samples`` points of its outer
    boundary equally spaced in arc length."""
    ring = shapely.LineString(polygon.exterior.coords)
    s = np.linspace(0.0, ring.length, samples, endpoint=False)
    points = shapely.get_coordinates(shapely.line_interpolate_point(ring, s))
    centre = np.array(polygon.centroid.coords[0])
    return np.hypot(*(points - centre).T)


def _lobes_and_mode(r):
    """Prominent maxima of the periodic r(s), and its dominant mode n >= 2 with amplitude."""
    coefficients = np.fft.rfft(r)
    mean = coefficients[0].real / r.size
    amplitudes = 2 * np.abs(coefficients[2:MAX_MODE + 1]) / r.size / mean
    mode = int(np.argmax(amplitudes)) + 2
    smooth = np.fft.irfft(np.where(np.arange(coefficients.size) <= MAX_MODE, coefficients, 0),
                          n=r.size)
    # three periods, so that a maximum at s = 0 and the prominence across s = 0 are seen
    peaks, _ = find_peaks(np.tile(smooth, 3), prominence=PROMINENCE * mean)
    lobes = int(np.count_nonzero((peaks >= r.size) & (peaks < 2 * r.size)))
    amplitude = float(amplitudes[mode - 2])
    return lobes, mode if amplitude >= MODE_FLOOR else 0, amplitude


def describe(polygons):
    """The :class:`Shape` of the region made of ``polygons`` (shapely Polygons, possibly
    with holes; empty ones and specks are dropped)."""
    polygons = [p for p in polygons if not p.is_empty and p.area > 0]
    if not polygons:
        return EMPTY
    total = sum(p.area for p in polygons)
    polygons = [p for p in polygons if p.area >= SPECK * total]
    area = float(sum(p.area for p in polygons))
    perimeter = float(sum(p.length for p in polygons))
    holes = sum(1 for p in polygons for ring in p.interiors
                if shapely.Polygon(ring).area >= SPECK * total)
    largest = max(polygons, key=lambda p: p.area)
    lobes, mode, amplitude = _lobes_and_mode(radius_of_arc_length(largest))
    return Shape(area=area, perimeter=perimeter,
                 isoperimetric=float(4 * np.pi * area / perimeter**2),
                 aspect=_aspect([largest]), lobes=lobes, mode=mode,
                 mode_amplitude=amplitude, components=len(polygons), holes=int(holes))
