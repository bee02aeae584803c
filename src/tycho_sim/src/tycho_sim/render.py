"""Renders what a camera sends of a Scene: a floor, e-pucks, tags, with optional realism effects.

Each drawn part (a tag, an e-puck shell, a plate) is a texture in its own metric frame, box-filtered
once per camera to about the camera's pixel size, then mapped into a pinhole picture with its exact
projection (the homography of its plane: a tilted camera's perspective too) and bilinear
interpolation: anti-aliased, with the true perspective. A raw camera's picture is then bent by its lens (each raw
pixel takes the pinhole picture where the lens shows it, tycho_sim.lens) and recorded through its
Bayer mosaic (one channel per pixel, RGGB); a rectified camera's is the pinhole picture of P, in bgr8.
Effects, all seeded: defocus (Gaussian), motion blur (speed × exposure, along the motion), sensor
noise (per sensor pixel), uneven light, a tiled floor. To keep a frame cheap the noisy backgrounds are
computed once (a small bank of noise images), and only the bodies are drawn per frame.
"""
import collections
import math

import cv2
import numpy as np

from tycho_common import aruco
from tycho_sim.camera import apply_homography
from tycho_sim.lens import bayer_channels, subsamples
from tycho_sim.world import EPUCK_RADIUS, MARKER_SIZE, TAG_HEIGHT, TAG_SIZE, BOARD_SIZE, \
    dictionary_sheet_size, rotation

Realism = collections.namedtuple('Realism', 'defocus_sigma exposure noise_sigma light_falloff tiled_floor')
Realism.__doc__ = """Image effects: defocus_sigma (px, Gaussian), exposure (s; motion blur = speed ×
exposure), noise_sigma (grey levels), light_falloff (relative darkening towards the image corners,
plus two brighter lamp spots), tiled_floor (bool)."""

#: 'default' is tuned so that small tags are sometimes missed, as in the real arena.
PRESETS = {
    'default': Realism(defocus_sigma=0.6, exposure=0.032, noise_sigma=3.0, light_falloff=0.35,
                       tiled_floor=True),
    'clean': Realism(defocus_sigma=0.0, exposure=0.0, noise_sigma=0.0, light_falloff=0.0,
                     tiled_floor=False),
}

TEXELS_PER_CELL = 16                       # a 4×4 marker has 6 × 6 cells with its border
TEXEL = MARKER_SIZE / 6 / TEXELS_PER_CELL  # m
INK, PAPER = 0.06, 0.88                    # albedo of the printed tags
EPUCK_BGR = (0.70, 0.72, 0.70)
BOARD_BGR = (0.45, 0.62, 0.72)
FLOOR_GREY = 0.45
NOISE_BANK = 4
SUPERSAMPLE = 3                            # bodies are drawn at 3 × 3 samples per pixel, then averaged
CAMERA_OUTPUTS = ('raw', 'rectified')      # what a camera sends: its driver's Bayer images, or image_proc's


def _premultiplied(bgr, alpha):
    return np.dstack([bgr * alpha[..., None], alpha]).astype(np.float32)


def tag_texture(dictionary, tag_id):
    """A 5 × 5 cm tag: the marker in a white margin."""
    side = int(round(TAG_SIZE / TEXEL))
    marker_side = int(round(MARKER_SIZE / TEXEL))
    albedo = np.full((side, side), PAPER, np.float32)
    start = (side - marker_side) // 2
    bitmap = aruco.marker_image(dictionary, tag_id, marker_side)
    albedo[start:start + marker_side, start:start + marker_side] = np.where(bitmap > 127, PAPER, INK)
    return _premultiplied(np.repeat(albedo[..., None], 3, axis=2), np.ones((side, side), np.float32))


def disc_texture(radius, bgr):
    side = 2 * int(math.ceil(radius / TEXEL)) + 2
    centre = (side - 1) / 2.0
    yy, xx = np.mgrid[0:side, 0:side]
    alpha = np.clip(radius / TEXEL - np.hypot(xx - centre, yy - centre) + 0.5, 0.0, 1.0)
    return _premultiplied(np.broadcast_to(np.array(bgr, np.float32), (side, side, 3)), alpha)


def rect_texture(width, height, bgr):
    shape = (int(round(height / TEXEL)), int(round(width / TEXEL)))
    return _premultiplied(np.broadcast_to(np.array(bgr, np.float32), shape + (3,)),
                          np.ones(shape, np.float32))


def box_filter(texture, factor):
    """`texture` averaged over factor × factor texels (padded with transparency to a multiple).

    Returns (texture, origin): origin is the texel coordinate of the texture's centre point.
    """
    h, w = texture.shape[:2]
    origin = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    if factor <= 1:
        return texture, origin
    pad_x, pad_y = (-w) % factor, (-h) % factor
    left, top = pad_x // 2, pad_y // 2
    padded = cv2.copyMakeBorder(texture, top, pad_y - top, left, pad_x - left, cv2.BORDER_CONSTANT, value=0)
    small = cv2.resize(padded, (padded.shape[1] // factor, padded.shape[0] // factor),
                       interpolation=cv2.INTER_AREA)
    return small, (origin + (left, top) + 0.5) / factor - 0.5


def motion_kernel(dx, dy):
    """Normalised blur kernel for a straight motion of (dx, dy) pixels during the exposure."""
    length = math.hypot(dx, dy)
    half = int(math.ceil(length / 2)) + 1
    kernel = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    t = np.linspace(-0.5, 0.5, max(2, int(math.ceil(length * 4))))
    x, y = half + t * dx, half + t * dy
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    # Each sample spread bilinearly over its four neighbours.
    for ox, oy, weight in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)),
                           (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        np.add.at(kernel, (y0 + oy, x0 + ox), weight)
    return kernel / kernel.sum()


def composite_over(target, texture, matrix):
    """Draws premultiplied `texture` over `target` (both h × w × 4), mapped by the 2 × 3 `matrix`
    (target ← texture), touching only the pixels it covers."""
    h, w = texture.shape[:2]
    corners = np.array([[-0.5, -0.5, 1], [w - 0.5, -0.5, 1], [w - 0.5, h - 0.5, 1], [-0.5, h - 0.5, 1]])
    span = corners @ np.asarray(matrix).T
    x0, y0 = max(0, int(math.floor(span[:, 0].min()))), max(0, int(math.floor(span[:, 1].min())))
    x1 = min(target.shape[1], int(math.ceil(span[:, 0].max())) + 1)
    y1 = min(target.shape[0], int(math.ceil(span[:, 1].max())) + 1)
    if x1 <= x0 or y1 <= y0:
        return
    shifted = np.array(matrix, np.float64)
    shifted[:, 2] -= (x0, y0)
    warped = cv2.warpAffine(texture, shifted, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    region = target[y0:y1, x0:x1]
    region[...] = warped + region * (1.0 - warped[..., 3:])


class CameraRenderer(object):
    """Draws Scenes as one Camera sends them: `output` 'raw' (a driver's bayer_rggb8 image, with the
    lens's distortion) or 'rectified' (bgr8 in the rectified pinhole P, as image_proc makes it)."""

    def __init__(self, camera, realism, seed, dictionary_name=aruco.DEFAULT_DICTIONARY, output='raw'):
        if output not in CAMERA_OUTPUTS:
            raise ValueError('unknown camera output %r (one of %s)' % (output, ', '.join(CAMERA_OUTPUTS)))
        self.camera = camera
        self.realism = realism
        self.seed = seed
        self.raw = output == 'raw'
        self.encoding = 'bayer_rggb8' if self.raw else 'bgr8'
        self.rng = np.random.default_rng(seed)        # the fixed parts: noise bank, lamps, floor speckle
        self.dictionary = aruco.get_dictionary(dictionary_name)
        # (h, w, 2) float32: the pinhole pixel each raw pixel shows.
        self.maps = np.dstack(camera.lens.ideal_maps()) if self.raw and camera.lens.distorts else None
        self.stretch = camera.lens.max_stretch() if self.maps is not None else 1.0
        self.channels = bayer_channels(0, 0, camera.width, camera.height) if self.raw else None
        self._textures = {}
        self._place(camera)
        self._build_backgrounds()

    def _place(self, camera):
        """Where `camera` (this one's lens, anywhere) looks: the planes' homographies."""
        self.camera = camera
        # The pinhole picture the bodies are drawn in: the lens's ideal one (K) or the rectified one (P).
        pinhole = camera.lens.K if self.raw else camera.rectified_matrix
        self.homography = camera.plane_homography(TAG_HEIGHT, pinhole)
        self.floor_homography = camera.plane_homography(0.0, pinhole)
        self.pixel_size = camera.metres_per_pixel(TAG_HEIGHT)

    def move_to(self, camera):
        """Films from `camera`, this camera moved (a bump): the floor is seen from there, the sensor's
        noise and light stay."""
        self._place(camera)
        self._build_clean()

    def _pinhole_of_pixels(self):
        """(h, w, 2): where each pixel of the sent image lies in the pinhole picture."""
        h, w = self.camera.height, self.camera.width
        if self.maps is not None:
            return self.maps.astype(np.float64)
        yy, xx = np.mgrid[0:h, 0:w]
        return np.stack([xx, yy], axis=-1).astype(np.float64)

    def _build_backgrounds(self):
        cam, fx = self.camera, self.realism
        h, w = cam.height, cam.width
        shape = (h, w) if self.raw else (h, w, 3)
        self.gain = self._light_gain(h, w) if fx.light_falloff > 0 else np.ones((h, w), np.float32)
        if fx.tiled_floor:      # the floor's speckle is drawn before the noise bank, as it always was
            self._speckle = cv2.GaussianBlur(self.rng.normal(0, 0.03, (h, w)).astype(np.float32), (0, 0), 1.5)
        if fx.noise_sigma > 0:
            self.noise = [np.rint(self.rng.normal(0.0, fx.noise_sigma, shape)).astype(np.int16)
                          for _ in range(NOISE_BANK)]
        else:
            self.noise = [np.zeros(shape, np.int16)]
        self.gain255 = 255.0 * self.gain if self.raw else (255.0 * self.gain)[..., None]
        self._build_clean()

    def _build_clean(self):
        """The empty floor as the camera sees it from where it is, with each noise of the bank."""
        h, w = self.camera.height, self.camera.width
        albedo = self._floor_albedo() if self.realism.tiled_floor else np.full((h, w), FLOOR_GREY, np.float32)
        clean = 255.0 * albedo * self.gain
        if not self.raw:
            clean = clean[..., None].repeat(3, axis=2)
        self.backgrounds = [np.clip(clean + n + 0.5, 0, 255).astype(np.uint8) for n in self.noise]

    def _light_gain(self, h, w):
        # On a coarse grid, then resized: vignetting plus two lamp spots.
        gh, gw = 31, 41
        yy, xx = np.mgrid[0:gh, 0:gw].astype(np.float64)
        r2 = ((xx - (gw - 1) / 2) / ((gw - 1) / 2)) ** 2 + ((yy - (gh - 1) / 2) / ((gh - 1) / 2)) ** 2
        gain = 1.0 - self.realism.light_falloff * r2 / 2
        for _ in range(2):
            cx, cy = self.rng.uniform(0, gw), self.rng.uniform(0, gh)
            gain += 0.12 * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * (gw / 5.0) ** 2))
        gain /= gain.max()
        return cv2.resize(gain.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)

    def _floor_albedo(self):
        # Tiles fixed in the world (0.5 m, 1 cm dark joints), seen on the floor plane z = 0.
        world = apply_homography(np.linalg.inv(self.floor_homography), self._pinhole_of_pixels())
        tile = 0.5
        ix, iy = np.floor(world[..., 0] / tile), np.floor(world[..., 1] / tile)
        shade = np.random.default_rng(7).uniform(0.38, 0.50, (64, 64))
        albedo = shade[(ix.astype(int) % 64), (iy.astype(int) % 64)]
        joint = (np.abs(world[..., 0] - np.round(world[..., 0] / tile) * tile) < 0.005) | \
                (np.abs(world[..., 1] - np.round(world[..., 1] / tile) * tile) < 0.005)
        albedo = np.where(joint, 0.22, albedo)
        return np.clip(albedo + self._speckle, 0.0, 1.0).astype(np.float32)

    def _layer_texture(self, layer):
        if layer.kind == 'tag':
            return tag_texture(self.dictionary, layer.tag_id)
        if layer.kind == 'epuck':
            return disc_texture(EPUCK_RADIUS, EPUCK_BGR)
        if layer.kind == 'board':
            return rect_texture(BOARD_SIZE, BOARD_SIZE, BOARD_BGR)
        return rect_texture(*dictionary_sheet_size(), bgr=(PAPER,) * 3)

    def _texture(self, body):
        """(texture, origin texel, texel size) of `body`: all layers composed in the body frame,
        defocused, box-filtered to about 1 / SUPERSAMPLE of this camera's pixel."""
        if body.layers not in self._textures:
            # Defocus is the same everywhere in the image: apply it once, to the texture.
            blur_texels = self.realism.defocus_sigma * self.pixel_size / TEXEL
            extent = int(math.ceil(body.radius / TEXEL + 3 * blur_texels)) + 2
            canvas = np.zeros((2 * extent, 2 * extent, 4), np.float32)
            centre = extent - 0.5
            for layer in body.layers:
                texture = self._layer_texture(layer)
                h, w = texture.shape[:2]
                # Layers share the body's orientation: a translation (rows grow towards −y).
                matrix = np.array([[1.0, 0.0, centre + layer.offset[0] / TEXEL - (w - 1) / 2.0],
                                   [0.0, 1.0, centre - layer.offset[1] / TEXEL - (h - 1) / 2.0]])
                composite_over(canvas, texture, matrix)
            if blur_texels > 0:
                canvas = cv2.GaussianBlur(canvas, (0, 0), blur_texels, borderType=cv2.BORDER_CONSTANT)
            factor = max(1, int(round(self.pixel_size / SUPERSAMPLE / TEXEL)))
            texture, origin = box_filter(canvas, factor)
            # 8-bit premultiplied BGRA: OpenCV warps it several times faster than float.
            texture = np.clip(texture * 255.0 + 0.5, 0, 255).astype(np.uint8)
            self._textures[body.layers] = (texture, origin, TEXEL * factor)
        return self._textures[body.layers]

    def render(self, scene, frame_index, extra_bodies=()):
        """Frame `frame_index` of `scene` at its current time (an image in `self.encoding`: h × w for
        bayer_rggb8, h × w × 3 for bgr8), with `extra_bodies` drawn over it (misreads on purpose,
        tycho_sim.misreads). Its noise is drawn from (seed, frame_index): the same frame whichever frames
        were rendered before (a camera renders only when watched)."""
        rng = np.random.default_rng((self.seed, frame_index))
        noise_index = int(rng.integers(len(self.noise)))
        frame = self.backgrounds[noise_index].copy()
        for body in list(scene.bodies) + list(extra_bodies):
            self._draw_body(frame, self.noise[noise_index], body, rng)
        return frame

    def _draw_body(self, frame, noise, body, rng):
        fx, cam, H = self.realism, self.camera, self.homography
        centre = apply_homography(H, (body.x, body.y))
        # The motion blur: the body's velocity through the projection's derivative at its centre.
        w = H[2] @ (body.x, body.y, 1.0)
        jacobian = (H[:2, :2] - np.outer(centre, H[2, :2])) / w
        blur = jacobian @ (body.vx, body.vy) * fx.exposure
        reach = body.radius / self.pixel_size + math.hypot(*blur) / 2 + 3 * fx.defocus_sigma + 2
        if self.maps is not None:
            # Centre, blur and reach in the raw image.
            ends = cam.lens.raw_from_ideal(np.array([centre, centre - blur / 2, centre + blur / 2]))
            centre, blur, reach = ends[0], ends[2] - ends[1], reach * self.stretch + 1
        x0, y0 = max(0, int(math.floor(centre[0] - reach))), max(0, int(math.floor(centre[1] - reach)))
        x1 = min(cam.width, int(math.ceil(centre[0] + reach)) + 1)
        y1 = min(cam.height, int(math.ceil(centre[1] + reach)) + 1)
        if x1 <= x0 or y1 <= y0:
            return
        h, w = y1 - y0, x1 - x0
        texture, origin, texel = self._texture(body)
        # texel → body frame (metres, y up) → world → pinhole pixel.
        local = np.array([[texel, 0.0, -origin[0] * texel], [0.0, -texel, origin[1] * texel]])
        world = rotation(body.yaw) @ local
        world[:, 2] += (body.x, body.y)
        texel_to_pinhole = H @ np.vstack([world, [0.0, 0.0, 1.0]])
        size = (w * SUPERSAMPLE, h * SUPERSAMPLE)
        if self.maps is None:
            # Supersampled patch ← texel, where the patch coordinate of pixel u is s · (u − x0 + 0.5) − 0.5.
            to_patch = np.array([[SUPERSAMPLE, 0.0, SUPERSAMPLE * (0.5 - x0) - 0.5],
                                 [0.0, SUPERSAMPLE, SUPERSAMPLE * (0.5 - y0) - 0.5], [0.0, 0.0, 1.0]])
            acc = cv2.warpPerspective(texture, to_patch @ texel_to_pinhole, size, flags=cv2.INTER_LINEAR,
                                      borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        else:
            # Through the lens: each supersample of the raw box takes the texture where the lens shows it
            # (pinhole → texel).
            pinhole = subsamples(self.maps, (x0, y0, x1, y1), SUPERSAMPLE)
            texel_xy = cv2.perspectiveTransform(pinhole, np.linalg.inv(texel_to_pinhole)).astype(np.float32)
            acc = cv2.remap(texture, texel_xy, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                            borderValue=0)
        acc = cv2.resize(acc, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        if math.hypot(*blur) > 0.3:
            acc = cv2.filter2D(acc, -1, motion_kernel(*blur), borderType=cv2.BORDER_CONSTANT)
        box = (slice(y0, y1), slice(x0, x1))
        if self.raw:
            alpha = acc[..., 3]
            colour = np.take_along_axis(acc[..., :3], self.channels[box][..., None], axis=2)[..., 0]
        else:
            alpha, colour = acc[..., 3:], acc[..., :3]
        # Where the body covers the frame (alpha), its picture replaces the background, with its own
        # sensor noise: a patch of the noise bank at a random place, so no two views share it.
        ny, nx = int(rng.integers(noise.shape[0] - h + 1)), int(rng.integers(noise.shape[1] - w + 1))
        under = frame[box].astype(np.float32)
        out = under * (1.0 - alpha) + colour * self.gain255[box] + alpha * noise[ny:ny + h, nx:nx + w]
        frame[box] = np.clip(out + 0.5, 0, 255).astype(np.uint8)
