"""Saving figures so that an output never destroys anything (io/output_file.h).

Every plot script saves through save(fig, path, ...): the figure is written to
a unique temporary in the target directory (O_EXCL), locked with an
open-file-description lock while it is written, synced, and os.replace()d to
`path` only when complete; on any exception, KeyboardInterrupt (SIGINT),
SIGTERM or SIGHUP the temporary is removed. An existing `path` that is not a
regular file (directory, FIFO, device, socket, symbolic link) is refused,
never replaced. The temporary's name and lock are those of smasim's own
io::OutputFile, so temporaries left by a SIGKILL (of a script or of smasim) are
removed by the next writer of the same path, in Python or C++:

    <up to 32 bytes of the name>.<FNV-1a 64 of the name, 16 hex>.<6 random>.partial

Scripts end with `safe_save.run(main, ...)`, so that SIGTERM and SIGHUP
unwind through save() and the script then dies of the signal, as it would have.
"""
import errno
import fcntl
import os
import secrets
import signal
import stat
import string
import struct
import sys

_KEPT_BYTES = 32
_SUFFIX = ".partial"
_RANDOM_CHARS = 6
_ALPHABET = string.ascii_uppercase + string.ascii_lowercase + string.digits
# Linux's value, for a Python without the constant (it has it since 3.9).
_F_OFD_SETLK = getattr(fcntl, "F_OFD_SETLK", 37)


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP (as SIGINT raises
    KeyboardInterrupt), so that save() removes its temporary."""

    def __init__(self, signum):
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def _raise_terminated(signum, _frame):
    raise Terminated(signum)


for _sig in (signal.SIGTERM, signal.SIGHUP):
    # Leave a signal alone that is ignored (nohup) or handled elsewhere.
    if signal.getsignal(_sig) == signal.SIG_DFL:
        signal.signal(_sig, _raise_terminated)


def _fnv1a64(data):
    h = 0xCBF29CE484222325
    for byte in data:
        h ^= byte
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def temporary_prefix(name):
    """The prefix of every temporary of the final file name `name`."""
    raw = os.fsencode(name)
    keep = min(len(raw), _KEPT_BYTES)
    while 0 < keep < len(raw) and (raw[keep] & 0xC0) == 0x80:  # never split a UTF-8 character
        keep -= 1
    return raw[:keep] + b"." + f"{_fnv1a64(raw):016x}".encode() + b"."


def _lock(fd):
    """Exclusive OFD lock on the whole file; the errno on failure, else 0."""
    # struct flock: l_type, l_whence, l_start, l_len, l_pid (+ padding).
    request = struct.pack("hhqqi4x", fcntl.F_WRLCK, os.SEEK_SET, 0, 0, 0)
    try:
        fcntl.fcntl(fd, _F_OFD_SETLK, request)
        return 0
    except OSError as e:
        return e.errno


def _remove_stale(directory, name):
    prefix = temporary_prefix(name)
    length = len(prefix) + _RANDOM_CHARS + len(_SUFFIX)
    try:
        entries = os.listdir(os.fsencode(directory))
    except OSError:
        return
    for entry in entries:
        if len(entry) != length or not entry.startswith(prefix) or not entry.endswith(_SUFFIX.encode()):
            continue
        candidate = os.path.join(os.fsencode(directory), entry)
        try:
            fd = os.open(candidate, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            # A live writer holds the lock: its temporary is not stale.
            if stat.S_ISREG(os.fstat(fd).st_mode) and _lock(fd) == 0:
                os.unlink(candidate)
        except OSError:
            pass
        finally:
            os.close(fd)


def _create_temporary(directory, name):
    prefix = temporary_prefix(name)
    for _ in range(100):
        random_part = "".join(secrets.choice(_ALPHABET) for _ in range(_RANDOM_CHARS))
        path = os.path.join(os.fsencode(directory), prefix + random_part.encode() + _SUFFIX.encode())
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
        except FileExistsError:
            continue
        error = _lock(fd)
        try:
            # A cleaner may have taken the fresh file for a stale one.
            ours = os.path.samestat(os.fstat(fd), os.lstat(path))
        except OSError:
            ours = False
        if error in (errno.EAGAIN, errno.EACCES) or not ours:
            os.close(fd)
            continue
        return fd, path
    raise OSError(f"{directory}: cannot create a temporary file for {name} (100 names taken)")


def _refuse_non_regular(path):
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if not stat.S_ISREG(st.st_mode):
        raise OSError(f"{path}: exists and is not a regular file; smasim replaces only regular files")


def save(fig, path, **savefig_kwargs):
    """fig.savefig(path, **savefig_kwargs), atomically (see the module doc)."""
    path = os.fspath(path)
    directory, name = os.path.split(path)
    directory = directory or "."
    _refuse_non_regular(path)
    _remove_stale(directory, name)
    savefig_kwargs.setdefault("format", os.path.splitext(name)[1].lstrip(".") or "png")
    fd, temporary = _create_temporary(directory, name)
    try:
        with os.fdopen(os.dup(fd), "wb") as f:  # the original fd keeps the lock
            fig.savefig(f, **savefig_kwargs)
            f.flush()
            os.fsync(f.fileno())
        _refuse_non_regular(path)
        os.replace(temporary, os.fsencode(path))
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise
    finally:
        os.close(fd)
    try:  # make the rename durable; some file systems cannot sync a directory
        dir_fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass


def run(main, *args):
    """Calls main(*args) and exits with its result; after SIGTERM or SIGHUP
    (once save() has cleaned up) the process dies of that signal."""
    try:
        result = main(*args)
    except Terminated as t:
        signal.signal(t.signum, signal.SIG_DFL)
        os.kill(os.getpid(), t.signum)
        raise SystemExit(128 + t.signum)  # not reached
    sys.exit(result)
