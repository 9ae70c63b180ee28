"""``vrr cache info|clear``: the on-disk PSF cache (:mod:`vrr.pointspread.cache`)."""

from __future__ import annotations

import argparse

from vrr.cli.options import add_actions, add_command

__all__ = ["add_parser"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "cache", help="show or empty the on-disk PSF cache",
        description="""
            The PSF cache on disk: $VRR_PSF_CACHE, else $XDG_CACHE_HOME/vrr/psf (~/.cache/vrr/psf);
            VRR_PSF_CACHE=off turns it off. It is bounded by $VRR_PSF_CACHE_MB megabytes (least
            recently used entries go first).
        """,
        examples=("vrr cache info", "vrr cache clear"),
    )
    inner = add_actions(parser, "cache commands")
    add_command(inner, "info", help="folder, entries and size of the PSF cache",
                description="Print the PSF cache's folder, entry count, size and bound.",
                func=_info)
    add_command(inner, "clear", help="delete every entry of the PSF cache",
                description="Delete every PSF cache entry (files named by their key; nothing "
                            "else in the folder is touched).", func=_clear)


def _info(args: argparse.Namespace) -> int:
    from vrr.pointspread.cache import disk_usage

    usage = disk_usage()
    if usage is None:
        print("PSF disk cache: off (VRR_PSF_CACHE=off)")
        return 0
    print(f"PSF disk cache: {usage.folder}")
    print(f"entries: {usage.entries}")
    print(f"size: {usage.bytes / 2**20:.1f} MB of {usage.limit_bytes / 2**20:.0f} MB "
          f"(VRR_PSF_CACHE_MB)")
    return 0


def _clear(args: argparse.Namespace) -> int:
    from vrr.pointspread.cache import clear_disk, disk_usage

    usage = disk_usage()
    if usage is None:
        print("PSF disk cache: off (VRR_PSF_CACHE=off); nothing to clear")
        return 0
    removed = clear_disk()
    print(f"removed {removed} entries from {usage.folder}")
    return 0
