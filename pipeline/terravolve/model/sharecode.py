"""Share codes: a genome as a short text to send in a message (``tv-EQAAB-…``).

The bytes are a header (the code format's version in the high four bits, the profile's number
in PROFILE_NUMBERS in the low four), the gene codes in the profile's order (20 for the paper's
profiles and landscape, 26 for explorer), and a CRC-16 (CCITT, ``binascii.crc_hqx`` from
0xffff) of everything before it: 23 to 29 bytes, written in base32 (RFC 4648's A–Z and 2–7,
no padding) after ``tv-``, in groups of five. Reading ignores case, spaces and dashes.

One character typed wrong changes at most five neighbouring bits: a CRC of 16 bits catches
every such burst, and a change in the last character's unused bits is caught because a code
must be the one its bytes write (canonical). Only genomes of the shipped profiles have a code;
the code names the profile, so the same code opens the same landscape wherever that profile
ships with the same bounds.
"""

from __future__ import annotations

import base64
import binascii
import re
from dataclasses import dataclass
from pathlib import Path

from terravolve.core.errors import GenomeError
from terravolve.core.paths import parse_genome_id
from terravolve.model.genome import Genome, Operation, Origin
from terravolve.model.profile import load_profile

FORMAT_VERSION = 1
PREFIX = "tv"
GROUP = 5
#: The shipped profiles' numbers in a code (never renumber one; 0 and 5..15 are free).
PROFILE_NUMBERS = {"experiment1": 1, "experiment2": 2, "explorer": 3, "landscape": 4}
PROFILE_NAMES = {number: name for name, number in PROFILE_NUMBERS.items()}
#: The operation a genome opened from a code records (its parameter ``code``: the text).
CODE_OPERATION = "share-code"
ALPHABET = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZ234567")


@dataclass(frozen=True)
class SharedGenome:
    """What a code holds: a profile's name and the gene codes in that profile's order."""

    profile: str
    codes: tuple[int, ...]


def _checksum(data: bytes) -> bytes:
    return binascii.crc_hqx(data, 0xFFFF).to_bytes(2, "big")


def _text(data: bytes) -> str:
    body = base64.b32encode(data).decode("ascii").rstrip("=")
    return "-".join([PREFIX, *(body[i:i + GROUP] for i in range(0, len(body), GROUP))])


def encode_share_code(profile: str, codes: tuple[int, ...]) -> str:
    """The code of a profile's genes.

    Raises:
        GenomeError: the profile is not one of the shipped ones (it has no number).
    """
    if profile not in PROFILE_NUMBERS:
        raise GenomeError(f"profile {profile!r} has no share code (only {', '.join(PROFILE_NUMBERS)} do)")
    payload = bytes([FORMAT_VERSION << 4 | PROFILE_NUMBERS[profile], *codes])
    return _text(payload + _checksum(payload))


def share_code(genome: Genome) -> str:
    """A genome's share code (its profile and gene codes; not its id or origin)."""
    return encode_share_code(genome.profile, genome.codes)


def share_code_or_none(genome: Genome) -> str | None:
    """The share code, or None for a genome of a profile that has none."""
    return share_code(genome) if genome.profile in PROFILE_NUMBERS else None


def read_share_code(text: str) -> SharedGenome:
    """What a share code holds.

    Raises:
        GenomeError: not a code, a character outside base32, a checksum that does not match
            (a character typed wrong), an unknown version or profile (exit 3).
    """
    shown = text.strip()[:80]
    compact = re.sub(r"[\s-]", "", text).upper()
    if not compact.startswith(PREFIX.upper()):
        raise GenomeError(f"{shown!r} is not a genome code (one starts with {PREFIX}-)")
    body = compact[len(PREFIX):]
    bad = sorted(set(body) - ALPHABET)
    if bad:
        raise GenomeError(f"genome code {shown!r}: {bad[0]!r} is not a character of a code (A-Z, 2-7): mistyped?")
    if len(body) % 8 in (1, 3, 6) or len(body) < 8:
        raise GenomeError(f"genome code {shown!r} has {len(body)} characters, which no code has: "
                          "a character missing or one too many?")
    data = base64.b32decode(body + "=" * (-len(body) % 8))
    if _text(data).replace("-", "")[len(PREFIX):] != body or data[-2:] != _checksum(data[:-2]):
        raise GenomeError(f"genome code {shown!r} does not check (its checksum does not match): "
                          "a character is mistyped, missing or one too many")
    version, number = data[0] >> 4, data[0] & 0x0F
    if version != FORMAT_VERSION:
        raise GenomeError(f"genome code {shown!r} is of code version {version}; this Terravolve reads "
                          f"version {FORMAT_VERSION}")
    if number not in PROFILE_NAMES:
        raise GenomeError(f"genome code {shown!r} names profile number {number}, which this Terravolve lacks")
    return SharedGenome(PROFILE_NAMES[number], tuple(data[1:-2]))


def genome_from_share_code(text: str, gid: str, root: Path | None = None) -> Genome:
    """The genome a share code holds, with id ``gid`` and an origin recording the code.

    Args:
        text: the code.
        gid: the new genome's id.
        root: a run folder whose own profiles are looked up first (model.profile.load_profile).

    Raises:
        GenomeError: a bad code, or one whose genes are not its profile's (exit 3).
    """
    shared = read_share_code(text)
    profile = load_profile(shared.profile, Path.cwd() if root is None else root)
    if len(shared.codes) != len(profile.specs):
        raise GenomeError(f"genome code {text.strip()[:80]!r} has {len(shared.codes)} genes; profile "
                          f"{profile.name} has {len(profile.specs)}")
    origin = Origin("manual", None, (), (Operation(CODE_OPERATION, (("code", share_code_of(shared)),)),))
    return Genome(gid, parse_genome_id(gid)[0], profile.name, profile.specs, shared.codes, origin)


def share_code_of(shared: SharedGenome) -> str:
    return encode_share_code(shared.profile, shared.codes)
