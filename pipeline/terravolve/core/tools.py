"""Programs and optional packages a few commands need, found where the user has them.

The base install stays small: fly-over videos need an ffmpeg, either the system's (``apt-get
install ffmpeg``) or the one the ``video`` extra brings (``pip install 'terravolve[video]'``:
imageio-ffmpeg's static build). What is missing is one :class:`MissingExtraError` line naming
both fixes.
"""

from __future__ import annotations

import shutil

from terravolve.core.errors import MissingExtraError

#: How to get an ffmpeg, said wherever one is missing.
FFMPEG_FIX = "pip install 'terravolve[video]' (or apt-get install ffmpeg)"


def ffmpeg_path() -> str:
    """The ffmpeg to encode with: the ``video`` extra's (imageio-ffmpeg) if installed, else the system's.

    Raises:
        MissingExtraError: neither is there (exit 1).
    """
    try:
        import imageio_ffmpeg
    except ImportError:
        pass
    else:
        try:
            return str(imageio_ffmpeg.get_ffmpeg_exe())
        except RuntimeError:  # the package without its binary (an unusual platform)
            pass
    found = shutil.which("ffmpeg")
    if found is None:
        raise MissingExtraError(f"fly-over videos need ffmpeg: {FFMPEG_FIX}")
    return found
