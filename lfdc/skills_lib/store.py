"""The skill store: versioned skill folders on disk, written atomically and checked on load.

Each skill is ``<root>/<name>@<version>/`` holding ``manifest.json`` and its files. A new
skill is assembled in a staging folder inside the store and appears with one
``os.rename``, so readers never see half of one; two processes adding at once each get
their own version, because a rename onto an existing version fails and the loser takes
the next. The PD skills and the segment classifier are listed too, read-only: they ship
with lfdc (:func:`lfdc.skills_lib.registry.shipped_skills`).
"""

from __future__ import annotations

import builtins
import errno
import os
import re
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from lfdc.errors import UnknownSkillError
from lfdc.skills_lib import archive
from lfdc.skills_lib.manifest import (
    MANIFEST_FILE,
    NAME_PATTERN,
    SkillIntegrityError,
    SkillManifest,
    SkillStoreError,
    StoredSkill,
    file_problems,
    hash_folder,
    library_versions,
    read_manifest,
    utc_now,
    verify_skill_folder,
)
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:
    from lfdc.skills_lib.registry import SkillRegistry


__all__ = [
    "ENV_VAR",
    "ReadOnlySkillError",
    "SkillExistsError",
    "SkillIntegrityError",
    "SkillManifest",
    "SkillStore",
    "SkillStoreError",
    "StoredSkill",
    "default_root",
    "registry_with_store",
]

ENV_VAR = "LFDC_SKILLS"
STAGING_PREFIX = ".staging-"  # work folders inside the store; never listed
TRASH_PREFIX = ".trash-"  # a removed skill is renamed here first, so it vanishes at once
SKILL_FOLDER = re.compile(r"^(?P<name>[a-z][a-z0-9_]*)@(?P<version>[1-9][0-9]*)$")
# A work folder untouched this long belongs to a process that died (a copy takes seconds).
STALE_WORK_FOLDER_S = 24 * 3600.0
# Each failed rename means another process took that version; this bounds a livelock only.
MAX_COMMIT_ATTEMPTS = 1000


class SkillExistsError(SkillStoreError, FileExistsError):
    """That ``name@version`` is already stored (an import never overwrites one)."""


class ReadOnlySkillError(SkillStoreError):
    """The skill ships with lfdc and cannot be removed or exported."""


def default_root() -> Path:
    """``$LFDC_SKILLS``, else the per-user data folder (XDG), where ``lfdc learn`` stores skills."""
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_DATA_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".local" / "share"
    return base / "lfdc" / "skills"


def _sort_key(ref: str) -> tuple[str, int]:
    name, _, version = ref.partition("@")
    return name, int(version)


class SkillStore:
    """A folder of versioned skills, plus the read-only skills shipped with lfdc."""

    def __init__(self, root: Path | str | None = None, *, shipped: bool = True) -> None:
        self.root = Path(root).expanduser() if root is not None else default_root()
        self._include_shipped = shipped
        self._shipped: dict[str, StoredSkill] | None = None

    def __repr__(self) -> str:
        return f"SkillStore({str(self.root)!r})"

    # ----- looking up ---------------------------------------------------------------

    @property
    def shipped(self) -> dict[str, StoredSkill]:
        """The read-only skills that come with lfdc, by ref (empty with ``shipped=False``)."""
        if self._shipped is None:
            from lfdc.skills_lib.registry import shipped_skills

            found = shipped_skills() if self._include_shipped else []
            self._shipped = {skill.ref: skill for skill in found}
        return self._shipped

    def folders(self) -> dict[str, Path]:
        """Every ``name@version`` folder in the store, readable or not, by ref."""
        if not self.root.is_dir():
            return {}
        found = {}
        for path in self.root.iterdir():
            if SKILL_FOLDER.match(path.name) and path.is_dir() and not path.is_symlink():
                found[path.name] = path
        return dict(sorted(found.items(), key=lambda item: _sort_key(item[0])))

    def refs(self) -> list[str]:
        """Every ref the store answers to (its own and the shipped ones), sorted."""
        return sorted({*self.folders(), *self.shipped}, key=_sort_key)

    def versions(self, name: str) -> list[int]:
        return [_sort_key(ref)[1] for ref in self.refs() if ref.split("@")[0] == name]

    def resolve(self, ref: str) -> str:
        """The ``name@version`` that ``ref`` means: itself, or for a bare name the newest.

        ``lfdc validate`` reports this for task files that name a skill without a version.
        """
        name, at, version = ref.partition("@")
        if not re.match(NAME_PATTERN, name) or (at and not version.isdigit()):
            raise UnknownSkillError(
                f"malformed skill reference '{ref}' (expected name or name@version, e.g. transport@1)"
            )
        refs = self.refs()
        if at:
            if ref in refs:
                return ref
            raise UnknownSkillError(
                f"unknown skill '{ref}' in {self.root}{self._suggestion(ref, refs)}"
            )
        versions = self.versions(name)
        if not versions:
            names = sorted({r.split("@")[0] for r in refs})
            raise UnknownSkillError(
                f"no skill named '{name}' in {self.root}{did_you_mean(name, names)}"
            )
        return f"{name}@{max(versions)}"

    @staticmethod
    def _suggestion(ref: str, refs: Iterable[str]) -> str:
        refs = list(refs)
        hint = did_you_mean(ref, refs)
        if not hint:
            same_name = [r for r in refs if r.split("@")[0] == ref.split("@")[0]]
            hint = f" (did you mean '{same_name[-1]}'?)" if same_name else ""
        return hint

    def get(self, ref: str) -> StoredSkill:
        """The skill ``ref`` names, after checking every file's sha256 against its manifest."""
        ref = self.resolve(ref)
        if ref in self.shipped:
            skill = self.shipped[ref]
            problems = (
                file_problems(skill.path, skill.manifest.files) if skill.path.is_dir() else []
            )
            if problems:
                raise SkillIntegrityError(f"shipped skill '{ref}' refused: {problems[0]}")
            return skill
        path = self.folders()[ref]
        manifest = verify_skill_folder(path)
        if manifest.ref != ref:
            raise SkillIntegrityError(
                f"{path / MANIFEST_FILE}: names skill '{manifest.ref}' but its folder is '{ref}'"
            )
        return StoredSkill(manifest.name, _sort_key(ref)[1], path, manifest)

    def list(self) -> list[StoredSkill]:
        """Shipped skills and every stored skill whose manifest reads (files not hashed here)."""
        skills = list(self.shipped.values())
        for ref, path in self.folders().items():
            try:
                manifest = read_manifest(path)
            except SkillIntegrityError:
                continue  # reported by damaged()
            if manifest.ref == ref and ref not in self.shipped:
                skills.append(StoredSkill(manifest.name, _sort_key(ref)[1], path, manifest))
        return sorted(skills, key=lambda s: (s.name, s.version))

    def damaged(self) -> dict[str, str]:
        """Store folders that :meth:`list` leaves out, by ref, with why."""
        listed = {s.ref for s in self.list() if not s.read_only}
        problems = {}
        for ref, path in self.folders().items():
            if ref in listed:
                continue
            try:
                manifest = read_manifest(path)
            except SkillIntegrityError as exc:
                problems[ref] = str(exc)
                continue
            if ref in self.shipped:
                problems[ref] = f"{path}: shadowed by the skill of that name shipped with lfdc"
            else:
                problems[ref] = f"{path / MANIFEST_FILE}: names skill '{manifest.ref}', not '{ref}'"
        for path in sorted(self.root.iterdir()) if self.root.is_dir() else []:
            if SKILL_FOLDER.match(path.name) and (path.is_symlink() or not path.is_dir()):
                problems[path.name] = f"{path}: a link or a file, not a skill folder"
        return problems

    def check(self) -> None:
        """Refuse a store holding any damaged skill, naming the first problem.

        Commands that read the whole store (``run``, ``eval``, ``compile``) must not skip a
        damaged version quietly: a bare name would then mean an older one.
        """
        found = dict(self.damaged())
        for skill in self.list():
            files = [] if skill.read_only else self.problems(skill)
            if files:
                found[skill.ref] = f"skill '{skill.ref}' refused: {files[0]}"
        if found:
            ref = min(found, key=_sort_key)
            more = f" (and {len(found) - 1} more damaged skill(s))" if len(found) > 1 else ""
            raise SkillIntegrityError(
                f"{found[ref]}{more}; a damaged skill is never used: fix or delete {self.root / ref}"
            )

    def problems(self, skill: StoredSkill) -> builtins.list[str]:
        """Every file of ``skill`` that differs from its manifest (empty: intact)."""
        if not skill.path.is_dir():
            return []
        return file_problems(skill.path, skill.manifest.files)

    # ----- writing ------------------------------------------------------------------

    def add(self, folder: Path | str, manifest: SkillManifest) -> StoredSkill:
        """Store a copy of an assembled skill folder as ``manifest.version`` if free, else the next.

        The manifest's ``files`` are filled from the folder; any it lists already must match
        (a file written by a ``save`` that returned its hash). Missing library versions and the
        creation time are filled in. The source folder is left as it was.
        """
        source = Path(folder)
        if not source.is_dir():
            raise SkillStoreError(f"{source}: not a folder")
        actual = hash_folder(source)
        differs = [p for p in file_problems(source, manifest.files) if "extra file" not in p]
        if differs:
            raise SkillIntegrityError(f"cannot add skill '{manifest.name}': {differs[0]}")
        with self._writing(f"add skill '{manifest.name}'"), self._staging() as staging:
            payload = staging / "skill"
            shutil.copytree(source, payload, ignore=_top_level_manifest(source))
            copied = hash_folder(payload)
            if copied != actual:
                raise SkillStoreError(f"{source}: files changed while being copied; add it again")
            complete = manifest.model_copy(
                update={
                    "files": actual,
                    "library_versions": manifest.library_versions or library_versions(),
                    "created_utc": manifest.created_utc or utc_now(),
                }
            )
            return self._commit(payload, complete, preferred=manifest.version, exact=False)

    def remove(self, ref: str) -> StoredSkill | None:
        """Delete ``name@version`` (a version is required: a bare name is too easy to regret)."""
        if "@" not in ref:
            newest = self.resolve(ref)
            raise SkillStoreError(
                f"say which version to remove: '{ref}' alone means the newest, '{newest}'"
            )
        ref = self.resolve(ref)
        if ref in self.shipped:
            raise ReadOnlySkillError(f"skill '{ref}' ships with lfdc (read-only): cannot remove it")
        path = self.folders()[ref]
        try:
            skill: StoredSkill | None = self.get(ref)
        except SkillIntegrityError:
            skill = None  # a damaged skill can still be removed
        with self._writing(f"remove skill '{ref}'"):
            trash = Path(tempfile.mkdtemp(prefix=f"{TRASH_PREFIX}{ref}-", dir=self.root))
            try:
                os.rename(path, trash / "skill")
            except FileNotFoundError:
                raise UnknownSkillError(f"skill '{ref}' was removed meanwhile") from None
            finally:
                shutil.rmtree(trash, ignore_errors=True)
        return skill

    def export(self, ref: str, out_tar: Path | str) -> Path:
        """Write the (verified) skill as a reproducible ``.tar.gz`` holding ``name@version/``."""
        skill = self.get(ref)
        if skill.read_only:
            raise ReadOnlySkillError(
                f"skill '{skill.ref}' ships with lfdc (read-only): every installation has it"
            )
        with self._writing(f"export skill '{skill.ref}' to {out_tar}"):
            return archive.write_archive(skill.path, skill.ref, Path(out_tar))

    def import_(self, tar: Path | str, *, new_version: bool = False) -> StoredSkill:
        """Store the skill in an exported archive under its own version, checked first.

        An existing version is never overwritten: an identical one is returned as it is,
        a different one is refused unless ``new_version`` stores it as the next free version.
        """
        tar = Path(tar)
        with self._writing(f"import {tar}"), self._staging() as staging:
            top = archive.extract_archive(tar, staging)
            manifest = read_manifest(top)
            if manifest.ref != top.name:
                raise SkillIntegrityError(
                    f"{tar}: {top.name}/{MANIFEST_FILE} names skill '{manifest.ref}', not '{top.name}'"
                )
            problems = file_problems(top, manifest.files, shown_as=f"{tar}:{top.name}")
            if problems:
                raise SkillIntegrityError(f"{tar}: skill '{manifest.ref}' refused: {problems[0]}")
            if manifest.ref in self.refs() and not new_version:
                return self._existing_identical(manifest, tar)
            return self._commit(top, manifest, preferred=manifest.version, exact=not new_version)

    def _existing_identical(self, manifest: SkillManifest, tar: Path) -> StoredSkill:
        existing = self.get(manifest.ref)
        if existing.manifest == manifest:
            return existing
        raise SkillExistsError(
            f"{tar}: skill '{manifest.ref}' is already in {self.root} with other files; "
            f"import it with --new-version to store it as the next free version"
        )

    def _staging(self) -> _Staging:
        self.root.mkdir(parents=True, exist_ok=True)
        self._sweep()
        return _Staging(Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.root)))

    def _sweep(self) -> None:
        """Delete work folders a killed process left behind (old enough to be nobody's now)."""
        now = time.time()
        for path in self.root.glob(".*-*"):
            if not path.name.startswith((STAGING_PREFIX, TRASH_PREFIX)):
                continue
            try:
                stale = now - path.stat().st_mtime > STALE_WORK_FOLDER_S
            except FileNotFoundError:
                continue
            if stale:
                shutil.rmtree(path, ignore_errors=True)

    @contextmanager
    def _writing(self, action: str) -> Iterator[None]:
        """Turn a file system refusal (permissions, a full disk, a file in the way) into one line."""
        try:
            yield
        except SkillStoreError:
            raise  # SkillExistsError is an OSError too: keep it as it is
        except OSError as exc:
            raise SkillStoreError(f"{self.root}: cannot {action}: {exc}") from None

    def _next_version(self, name: str) -> int:
        return max(self.versions(name), default=0) + 1

    def _commit(
        self, payload: Path, manifest: SkillManifest, *, preferred: int | None, exact: bool
    ) -> StoredSkill:
        """Rename ``payload`` into place as ``name@version``; a taken version is never replaced."""
        for _ in range(MAX_COMMIT_ATTEMPTS):
            taken = set(self.versions(manifest.name))
            if preferred is not None and (preferred not in taken or exact):
                version = preferred
            else:
                version = max(taken, default=0) + 1
            ref = f"{manifest.name}@{version}"
            if exact and ref in self.shipped:
                raise SkillExistsError(f"skill '{ref}' ships with lfdc; cannot store another")
            final = manifest.model_copy(update={"version": version})
            (payload / MANIFEST_FILE).write_text(final.to_json(), encoding="utf-8")
            try:
                os.rename(payload, self.root / ref)
            except OSError as exc:
                if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                    raise
                if exact:
                    raise SkillExistsError(
                        f"skill '{ref}' is already in {self.root}; it was not overwritten"
                    ) from None
                preferred = None  # someone else took it: the next free one
                continue
            return StoredSkill(manifest.name, version, self.root / ref, final)
        raise SkillStoreError(f"{self.root}: no free version of '{manifest.name}' found")


def _top_level_manifest(source: Path) -> Callable[[str, list[str]], list[str]]:
    """A copytree ``ignore`` that skips only ``source/manifest.json`` (the store writes its own)."""

    def ignore(folder: str, names: list[str]) -> list[str]:
        return [MANIFEST_FILE] if Path(folder) == source and MANIFEST_FILE in names else []

    return ignore


class _Staging:
    """A work folder inside the store, removed on exit whatever happened."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __enter__(self) -> Path:
        return self.path

    def __exit__(self, *exc: object) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


def registry_with_store(
    store: SkillStore, base: SkillRegistry | None = None, *, check: bool = True
) -> SkillRegistry:
    """The apriori skills (or ``base``'s) plus every learned skill in ``store``.

    ``check``: refuse a store holding a damaged skill first (:meth:`SkillStore.check`, every
    file hashed), before any work; the learned skill verifies its folder again when it loads.
    """
    from lfdc.skills_lib.registry import APRIORI_SKILLS, SkillRegistry, learned_spec

    if check:
        store.check()
    registry = SkillRegistry(base if base is not None else APRIORI_SKILLS)
    for skill in store.list():
        if skill.manifest.kind == "learned" and skill.ref not in registry:
            registry.register(learned_spec(skill))
    return registry
