"""Files written atomically: a reader sees the old file or the new one, never a part."""
import contextlib
import os
import tempfile


@contextlib.contextmanager
def atomic_output(path):
    """Yields a temporary path beside `path` (same extension, for writers that go by it) to write
    the new file to; on success it is fsynced and renamed over `path`, on an exception removed."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=directory, prefix='.' + os.path.basename(path) + '.',
                                         suffix=os.path.splitext(path)[1])
    os.close(handle)
    try:
        yield temporary
        os.chmod(temporary, 0o644)
        with open(temporary, 'rb+') as stream:
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)


def write_atomically(path, text):
    """Replaces `path` with `text`."""
    with atomic_output(path) as temporary:
        with open(temporary, 'w') as stream:
            stream.write(text)
