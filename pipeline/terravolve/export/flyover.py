"""Fly-overs: an animation over a genome's landscape, frames rendered like pictures, encoded to MP4.

The camera starts where the picture's stands (x = 0, z = 0, looking north at the
picture's pitch) and flies north at FLIGHT_SPEED. Its altitude keeps it clear of the
terrain: POV-Ray evaluates the landscape's own Height function along the flight path
and beside it (export/probe.py); the camera flies CLEARANCE above the highest ground
from CLIMB_WINDOW behind it to CLIMB_WINDOW + LOOK_AHEAD ahead, averaged over
CLIMB_WINDOW either side so it climbs smoothly, never lower than the picture's camera.
(A running average over +-w of running maxima over [-w, w + a] never falls below the
ground within [0, a] of where it is taken, so the camera stays CLEARANCE above every
ground sample from under it to LOOK_AHEAD ahead: it climbs before a mountain rather
than flying at its face, which filled whole frames.)

Each frame is a RenderJob of the landscape scene with the camera moved (and the
patterns that fade with distance from the camera moved with it): sandboxed, cached,
rendered in parallel on the render backends. ffmpeg (the ``video`` extra's, or the
system's: core.tools) encodes the frames to H.264 (yuv420p, converted with and tagged as
BT.709: primaries, transfer and matrix, limited range, so players show the colours the
frames have) in an MP4 with its index first (faststart), written by a rename; a key of the
frames' keys and the frame rate makes an up-to-date fly-over cost nothing.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core import atomic
from terravolve.core.errors import InputError, RenderError, SettingsError
from terravolve.core.paths import KEY_SUFFIX, LOG_SUFFIX, SCENE_SUFFIX, Layout, output_path
from terravolve.export.picture import check_export_settings, export_genomes, export_settings
from terravolve.export.probe import probe_heights
from terravolve.model.genome import Genome
from terravolve.render.generation import run_jobs
from terravolve.render.job import RenderJob, RenderRecord, RenderSummary
from terravolve.render.scene import (
    CAMERA_ALTITUDE,
    LOOK_AT_ALTITUDE,
    LOOK_AT_DISTANCE,
    TEMPLATE_NAME,
    format_number,
    format_vector,
    genome_camera,
    render_template,
    scene_values,
)
from terravolve.render.settings import RenderSettings

DEFAULT_FPS = 24.0
#: Metres per second the camera flies north (the mountains' features are kilometres across).
FLIGHT_SPEED = 1000.0
#: Metres the camera keeps above the highest ground near its track.
CLEARANCE = 400.0
#: Metres ahead and behind over which the ground's maximum is taken, then averaged.
CLIMB_WINDOW = 2000.0
#: Metres ahead of the camera that it stays CLEARANCE above (the view looks this far and
#: more: with the ground clear only under the camera, a slope 2-5 km ahead filled frames).
LOOK_AHEAD = 8000.0
#: Metres between the heights probed along the track, and the offsets across it probed too.
PATH_STEP = 50.0
TRACK_OFFSETS = (-500.0, -250.0, 0.0, 250.0, 500.0)
#: The most frames one fly-over may have (a typo such as --flyover 6000 is refused).
MAX_FRAMES = 20000
#: Frames per second a fly-over may play at (docs/pictures.py takes stills at 0.1; far fewer made an empty video).
MIN_FPS, MAX_FPS = 0.1, 120.0


@dataclass(frozen=True)
class CameraPose:
    """Where one frame's camera is (metres) and the point it looks at (north of it, a little lower)."""

    x: float
    z: float
    altitude: float
    #: How far the aim falls over LOOK_AT_DISTANCE (metres; negative: it rises): the picture's
    #: pitch (pose_drop), so the picture's max_gradient holds.
    drop: float = CAMERA_ALTITUDE - LOOK_AT_ALTITUDE

    @property
    def look_at(self) -> tuple[float, float, float]:
        return self.x, self.altitude - self.drop, self.z + LOOK_AT_DISTANCE


def pose_drop(genome: Genome) -> float:
    """How far a genome's picture's aim falls over LOOK_AT_DISTANCE (metres): a landscape's taller
    relief is looked up at (scene.Framing.for_relief), and its fly-over looks the same way."""
    camera = genome_camera(genome)
    return camera.altitude - camera.look_at_altitude


@dataclass(frozen=True)
class Flyover:
    """One fly-over: its MP4, its frames' folder and how many frames it has."""

    id: str
    path: Path
    frames_dir: Path
    frames: int


def frame_count(seconds: float, fps: float) -> int:
    """Frames of a ``seconds`` fly-over at ``fps`` (at least one).

    Raises:
        SettingsError: seconds or fps not positive, or too many frames (exit 3).
    """
    if not (math.isfinite(seconds) and seconds > 0 and math.isfinite(fps) and fps > 0):
        raise SettingsError(f"a fly-over needs positive seconds and frames per second, not {seconds:g} s "
                            f"at {fps:g} fps")
    if not MIN_FPS <= fps <= MAX_FPS:
        raise SettingsError(f"a fly-over plays at {MIN_FPS:g} to {MAX_FPS:g} frames per second, not {fps:g}")
    count = max(1, round(seconds * fps))
    if count > MAX_FRAMES:
        raise SettingsError(f"a fly-over of {seconds:g} s at {fps:g} fps is {count} frames, above "
                            f"the limit of {MAX_FRAMES}")
    return count


def track(count: int, fps: float) -> npt.NDArray[np.float64]:
    """How far north (metres) the camera is at each of ``count`` frames."""
    return np.asarray(FLIGHT_SPEED * np.arange(count) / fps, dtype=np.float64)


def probe_points(track_z: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The distances along the track to probe (every PATH_STEP, a window beyond each end) and the
    (x, z) points: each distance at every TRACK_OFFSETS across."""
    start = track_z[0] - CLIMB_WINDOW
    stop = track_z[-1] + CLIMB_WINDOW + LOOK_AHEAD
    along = np.arange(start, stop + PATH_STEP, PATH_STEP)
    offsets = np.asarray(TRACK_OFFSETS)
    points = np.stack([np.repeat(offsets[None, :], len(along), axis=0).ravel(),
                       np.repeat(along, len(offsets))], axis=1)
    return along, points


def camera_altitudes(along: npt.NDArray[np.float64], ground: npt.NDArray[np.float64],
                     track_z: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The camera's altitude at each ``track_z``, from the highest ``ground`` (metres) at each
    distance ``along`` the track: CLEARANCE over the maximum from CLIMB_WINDOW behind to
    CLIMB_WINDOW + LOOK_AHEAD ahead, averaged over CLIMB_WINDOW either side, at least the
    picture's camera altitude."""
    half = max(1, int(round(CLIMB_WINDOW / PATH_STEP)))
    ahead = half + int(round(LOOK_AHEAD / PATH_STEP))
    padded = np.pad(ground, (half, ahead), mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, half + ahead + 1)
    highest = np.maximum(windows.max(axis=1) + CLEARANCE, CAMERA_ALTITUDE)
    smooth = np.pad(highest, half, mode="edge")
    averaged = np.lib.stride_tricks.sliding_window_view(smooth, 2 * half + 1).mean(axis=1)
    # every maximum averaged at a point covers the ground from it to LOOK_AHEAD ahead
    return np.asarray(np.interp(track_z, along, np.maximum(averaged, CAMERA_ALTITUDE)), dtype=np.float64)


def flight_path(layout: Layout, genome: Genome, count: int, fps: float, *, sandbox: bool = True,
                timeout: float | None = None) -> list[CameraPose]:
    """The camera of each frame, clear of the terrain (its heights probed by POV-Ray)."""
    z = track(count, fps)
    along, points = probe_points(z)
    heights = probe_heights(layout, genome, points, "flight", sandbox=sandbox, timeout=timeout)
    if np.isnan(heights).any():
        raise RenderError("the height probe of the flight path found no height somewhere",
                          layout.probe_work_file(genome.id, "flight", LOG_SUFFIX))
    ground = heights.reshape(len(along), len(TRACK_OFFSETS)).max(axis=1)
    drop = pose_drop(genome)
    return [CameraPose(0.0, float(zi), float(a), drop) for zi, a in zip(z, camera_altitudes(along, ground, z), strict=True)]


def frame_text(genome: Genome, quality: str, pose: CameraPose) -> str:
    """The landscape scene with the camera at ``pose`` (the fading patterns centred on it)."""
    values = scene_values(genome, quality)
    look_x, look_y, look_z = pose.look_at
    values.update({
        "camera_x": format_number(pose.x),
        "camera_z": format_number(pose.z),
        "camera_altitude": format_number(pose.altitude),
        "look_at_altitude": format_number(look_y),
        "look_at_distance": format_number(look_z),
        "fade_origin": f" translate <{format_vector((pose.x, 0.0, pose.z))}>",
    })
    return render_template(TEMPLATE_NAME, values)


def plan_flyovers(layout: Layout, ids: Iterable[str], settings: RenderSettings, seconds: float,
                  *, fps: float = DEFAULT_FPS) -> tuple[list[RenderJob], dict[str, list[RenderJob]]]:
    """Every frame's job of the fly-overs of ``ids`` (one single-threaded POV-Ray each), and the
    jobs of each id in frame order. Probes each flight path (a small POV-Ray run per id).

    Raises:
        GenomeError: an id names no genome of the run (exit 3).
        SettingsError: an odd or empty size (H.264 in yuv420p needs even sides), or bad
            seconds or fps (exit 3).
        RenderError: a height probe failed (exit 4).
    """
    check_export_settings(settings)
    size, quality = settings.size, settings.quality
    if size[0] % 2 or size[1] % 2:
        raise SettingsError(f"a fly-over's size must be even in both sides (H.264 in yuv420p), "
                            f"not {size[0]}x{size[1]}")
    count = frame_count(seconds, fps)
    genomes = export_genomes(layout, ids)
    settings_dir = export_settings(layout)
    jobs: list[RenderJob] = []
    by_id: dict[str, list[RenderJob]] = {}
    for genome in genomes:
        poses = flight_path(layout, genome, count, fps, sandbox=settings.sandbox, timeout=settings.timeout)
        atomic.make_dir(layout.flyover_frames_dir(genome.id, size, quality, seconds, fps))

        def work(index: int, suffix: str, gid: str = genome.id) -> Path:
            return output_path(layout.flyover_work_file(gid, size, quality, seconds, fps, index, suffix))

        frames = [RenderJob(
            id=f"{genome.id}-frame-{index:04d}", scene=work(index, SCENE_SUFFIX),
            output=output_path(layout.flyover_frame(genome.id, size, quality, seconds, fps, index)),
            log=work(index, LOG_SUFFIX), key_file=work(index, KEY_SUFFIX), settings_dir=settings_dir,
            text=frame_text(genome, quality, pose), size=size, quality=quality, timeout=settings.timeout,
            retries=settings.retries, sandbox=settings.sandbox)
            for index, pose in enumerate(poses)]
        by_id[genome.id] = frames
        jobs += frames
    return jobs, by_id


def movie_key(frames: list[RenderJob], fps: float) -> str:
    """What an MP4 is made of: its frames' keys, in order, and the frame rate."""
    digest = hashlib.sha256(f"flyover {MP4_VERSION} {fps!r}".encode())
    for job in frames:
        digest.update(job.key.encode("ascii"))
    return digest.hexdigest()


#: ffmpeg's options for the MP4: H.264 in yuv420p, the RGB converted by BT.709's matrix into
#: limited range and every colour tag set to BT.709 (an untagged file is guessed at: BT.601
#: by many players at these sizes), the index at the front so it plays while it loads.
MP4_OPTIONS = ("-c:v", "libx264", "-preset", "medium", "-crf", "18",
               "-vf", "scale=out_color_matrix=bt709:out_range=tv,format=yuv420p,"
                      "setparams=color_primaries=bt709:color_trc=bt709:colorspace=bt709:range=tv",
               "-color_primaries", "bt709", "-color_trc", "bt709", "-colorspace", "bt709",
               "-color_range", "tv", "-movflags", "+faststart")
#: Bumped when MP4_OPTIONS change what an encoded file holds (an older movie is encoded again).
MP4_VERSION = 2


def encode_mp4(frames: list[Path], path: Path, fps: float) -> None:
    """Encode PNG frames (all one size) into an H.264 (yuv420p, BT.709) MP4 at ``path``, by a rename.

    Raises:
        MissingExtraError: no ffmpeg (exit 1).
        RenderError: a frame of another size, or ffmpeg failed (exit 4).
    """
    import subprocess

    from terravolve.core.images import read_rgb8
    from terravolve.core.tools import ffmpeg_path

    ffmpeg = ffmpeg_path()
    first = read_rgb8(frames[0])
    height, width = first.shape[:2]
    with atomic.replacing(path, suffix=path.suffix) as tmp:
        command = [ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                   "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", repr(fps),
                   "-i", "pipe:0", *MP4_OPTIONS, "-f", "mp4", str(tmp)]
        encoder = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE)
        assert encoder.stdin is not None and encoder.stderr is not None
        try:
            for index, frame in enumerate(frames):
                pixels = first if index == 0 else read_rgb8(frame)
                if pixels.shape[:2] != (height, width):
                    raise RenderError(f"frame is {pixels.shape[1]}x{pixels.shape[0]}, not {width}x{height}", frame)
                encoder.stdin.write(np.ascontiguousarray(pixels).tobytes())
            encoder.stdin.close()
            errors = encoder.stderr.read().decode("utf-8", "replace")
            if encoder.wait() != 0:
                raise RenderError(f"ffmpeg could not encode the fly-over: {' '.join(errors.split())[-300:]}", path)
        except BrokenPipeError:
            encoder.wait()
            errors = encoder.stderr.read().decode("utf-8", "replace")
            raise RenderError(f"ffmpeg stopped: {' '.join(errors.split())[-300:]}", path) from None
        finally:
            if encoder.poll() is None:
                encoder.kill()
                encoder.wait()


def export_flyovers(layout: Layout, ids: Iterable[str], settings: RenderSettings, seconds: float,
                    *, fps: float = DEFAULT_FPS, progress: bool = True,
                    on_record: Callable[[RenderRecord], None] | None = None
                    ) -> tuple[RenderSummary, list[Flyover]]:
    """Render the fly-overs of ``ids`` (frames in parallel, on ``settings``' backend) and encode each
    whose frames all rendered. Failed frames are recorded, not raised (``raise_for_failures()``)."""
    from terravolve.core.tools import ffmpeg_path

    ffmpeg_path()  # no ffmpeg: said before any frame is rendered
    jobs, by_id = plan_flyovers(layout, ids, settings, seconds, fps=fps)
    summary = run_jobs(jobs, n_jobs=settings.jobs, backend=settings.backend, progress=progress, on_record=on_record, options=settings.options,
                       label="fly-over", unit="frame")
    failed = set(summary.failed)
    size, quality = settings.size, settings.quality
    done = []
    for gid, frames in by_id.items():
        if any(job.id in failed for job in frames):
            continue
        path = layout.flyover_file(gid, size, quality, seconds, fps)
        key_file = layout.flyover_key_file(gid, size, quality, seconds, fps)
        key = movie_key(frames, fps)
        if not (_stored_key(key_file) == key and atomic.has_content(path)):  # 0 bytes: never up to date
            key_file.unlink(missing_ok=True)
            encode_mp4([job.output for job in frames], path, fps)
            atomic.write_text(key_file, key + "\n")
        done.append(Flyover(gid, path, layout.flyover_frames_dir(gid, size, quality, seconds, fps), len(frames)))
    return summary, done


def _stored_key(key_file: Path) -> str | None:
    try:
        return atomic.read_regular(key_file).decode("ascii").strip()
    except (OSError, InputError, UnicodeDecodeError):
        return None
