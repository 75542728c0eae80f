"""Skill archives: one ``name@version/`` folder in a ``.tar.gz``, written reproducibly, read warily.

An archive comes from someone else, so before anything is extracted every member must be a
plain file or folder under the one skill folder: absolute paths, ``..``, links and devices
are refused by name, and extraction itself goes through tarfile's ``data`` filter as well.
"""

from __future__ import annotations

import gzip
import io
import tarfile
from pathlib import Path, PurePosixPath

from lfdc.files import atomic_write_bytes
from lfdc.skills_lib.manifest import MANIFEST_FILE, SkillStoreError, relative_path_problem

FILE_MODE = 0o644  # members are written with fixed metadata: the same skill, the same bytes
# Most bytes an archive may hold, packed or unpacked: a stored SAC policy is well under 10 MB.
MAX_ARCHIVE_BYTES = 2**30
# Most members: a learned skill is a few files.
MAX_ARCHIVE_MEMBERS = 10_000


class UnsafeArchiveError(SkillStoreError):
    """An archive member would land outside its skill folder, or is not a plain file."""


def write_archive(folder: Path, ref: str, out_tar: Path) -> Path:
    """Pack ``folder`` as ``ref/`` into ``out_tar`` (atomically; no times, owners or modes kept)."""
    buffer = io.BytesIO()
    with (
        gzip.GzipFile(fileobj=buffer, mode="wb", mtime=0) as gz,
        tarfile.open(fileobj=gz, mode="w", format=tarfile.PAX_FORMAT) as tar,
    ):
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            data = path.read_bytes()
            info = tarfile.TarInfo(f"{ref}/{path.relative_to(folder).as_posix()}")
            info.size, info.mode, info.mtime = len(data), FILE_MODE, 0
            tar.addfile(info, io.BytesIO(data))
    atomic_write_bytes(out_tar, buffer.getvalue())
    return out_tar


def _member_problem(member: tarfile.TarInfo) -> str | None:
    if member.name.startswith("/") or PurePosixPath(member.name).is_absolute():
        return "absolute path"
    if ".." in PurePosixPath(member.name).parts:
        return "path with '..'"
    if member.issym() or member.islnk():
        return f"link (to '{member.linkname}')"
    if not (member.isfile() or member.isdir()):
        return "device, fifo or other special file"
    return None


def _skill_folder(members: list[tarfile.TarInfo], tar: Path) -> str:
    """The one top folder all members lie in, after refusing every unsafe member by name."""
    tops = set()
    for member in members:
        problem = _member_problem(member)
        if problem:
            raise UnsafeArchiveError(f"{tar}: member '{member.name}': {problem}; refused")
        parts = PurePosixPath(member.name).parts
        if parts and parts[0] != ".":
            tops.add(parts[0])
        if len(parts) > 1 and relative_path_problem("/".join(parts[1:])):
            raise UnsafeArchiveError(f"{tar}: member '{member.name}': not a plain path; refused")
    if len(tops) != 1:
        raise SkillStoreError(
            f"{tar}: expected one skill folder (name@version/), found {sorted(tops) or 'none'}"
        )
    top = tops.pop()
    if not any(m.name in (f"{top}/{MANIFEST_FILE}", f"./{top}/{MANIFEST_FILE}") for m in members):
        raise SkillStoreError(f"{tar}: no {top}/{MANIFEST_FILE}: not a skill archive")
    return top


def _bounded_members(archive: tarfile.TarFile, tar: Path) -> list[tarfile.TarInfo]:
    """The members, read one header at a time: a gzip bomb is refused at its first big header."""
    members: list[tarfile.TarInfo] = []
    total = 0
    for member in archive:
        members.append(member)
        total += member.size
        if total > MAX_ARCHIVE_BYTES:
            raise SkillStoreError(
                f"{tar}: member '{member.name}': the archive unpacks to more than "
                f"{MAX_ARCHIVE_BYTES // 2**20} MiB, the most a skill may hold; refused"
            )
        if len(members) > MAX_ARCHIVE_MEMBERS:
            raise SkillStoreError(
                f"{tar}: more than {MAX_ARCHIVE_MEMBERS} members, the most a skill may hold; refused"
            )
    return members


def extract_archive(tar: Path, into: Path) -> Path:
    """Extract a skill archive into ``into`` and return the skill folder there."""
    if tar.is_file() and tar.stat().st_size > MAX_ARCHIVE_BYTES:
        raise SkillStoreError(
            f"{tar}: larger than {MAX_ARCHIVE_BYTES // 2**20} MiB, the most a skill may hold"
        )
    if tar.exists() and not tar.is_file():
        raise SkillStoreError(f"{tar}: not a readable skill archive (.tar.gz): not a plain file")
    try:
        with tarfile.open(tar, mode="r:*") as archive:
            members = _bounded_members(archive, tar)
            top = _skill_folder(members, tar)
            archive.extractall(into, members=members, filter="data")
    except FileNotFoundError:
        raise SkillStoreError(f"{tar}: no such file") from None
    except tarfile.FilterError as exc:
        raise UnsafeArchiveError(f"{tar}: {exc}; refused") from None
    except tarfile.ReadError:  # its message lists every compression tried, one per line
        raise SkillStoreError(
            f"{tar}: not a readable skill archive (.tar.gz): not a tar file, plain or compressed"
        ) from None
    except (tarfile.TarError, EOFError, OSError, gzip.BadGzipFile) as exc:
        raise SkillStoreError(f"{tar}: not a readable skill archive (.tar.gz): {exc}") from None
    folder = into / top
    if not folder.is_dir():
        raise SkillStoreError(f"{tar}: {top} is not a folder")
    return folder
