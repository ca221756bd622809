"""One run, one graph: what a run claims before it starts anything, so that two runs
never mix (docs/faults.md, "One run, one graph").

- **The ROS domain.** ``--domain-id N`` (0..`DOMAIN_MAX`) must be the run's own: after
  waiting `runner.discovery_time` wall s for discovery, no participant may publish /clock
  or a single-publisher topic of the graph (auv_common.single_publisher), else the run is
  refused naming the topics and the nodes found. ``--domain-id auto`` takes the first
  domain of a range on which discovery shows no node at all. Either way the run then holds
  a lock on the domain (`domain_lock_path`), so that two runs on this machine that start
  at the same instant (and so cannot yet see each other's nodes) do not both take it.
- **Where the domain and the discovery range come from.** Without --domain-id, the
  user's ``ROS_DOMAIN_ID`` when it is set, else auto (`domain_choice`); the user's
  ``ROS_AUTOMATIC_DISCOVERY_RANGE`` when set, else LOCALHOST (`discovery_choice`). The
  run says which in its first line, e.g. ``ROS_DOMAIN_ID 101 (auto)``.
- **The output folder.** A run holds a lock file in its folder (`FOLDER_LOCK`) from
  before it writes anything there until it ends; a second run into the same folder is
  refused and touches nothing of the first.

Locks are ``fcntl.flock`` on an open file: the kernel releases them when the process
ends, however it ends, so a killed run leaves no stale lock (the file stays, unlocked).
The file holds the holder's pid and folder, for the refusal's message.
"""

import fcntl
import os
import shutil
import tempfile

from auv_common.single_publisher import graph_topic_names, over_limit, publishers_by_topic

DOMAIN_MAX = 232          # the largest ROS_DOMAIN_ID on Linux (Fast DDS's port mapping)
AUTO = 'auto'
DEFAULT_AUTO_RANGE = '101:132'   # BASE:SPAN of --domain-id auto: 101..232 (tests: 1..100)
FOLDER_LOCK = 'run.lock'
BUSY_SHOWN = 4            # the domains in use that a refusal of auto names


DISCOVERY_RANGES = ('OFF', 'LOCALHOST', 'SUBNET', 'SYSTEM_DEFAULT')  # rmw's values
DEFAULT_DISCOVERY = 'LOCALHOST'   # a run's graph stays on this machine unless asked
# scripts/env.sh sets ROS_AUTOMATIC_DISCOVERY_RANGE to LOCALHOST when it is unset, and
# this variable to the same value, so that a run knows the range was not the user's.
DISCOVERY_DEFAULTED_ENV = 'AUV_DISCOVERY_RANGE_DEFAULTED'


class Refused(Exception):
    """A run refused before it started anything: one line saying why."""


def parse_domain_id(text):
    """An int in 0..DOMAIN_MAX, or AUTO, from the text of --domain-id (Refused else)."""
    if text is None or str(text).strip().lower() == AUTO:
        return AUTO
    try:
        value = int(str(text).strip())
    except ValueError:
        raise Refused(f'--domain-id: expected an integer in 0..{DOMAIN_MAX} or {AUTO}, '
                      f'got {text!r}') from None
    if not 0 <= value <= DOMAIN_MAX:
        raise Refused(f'--domain-id: ROS_DOMAIN_ID must be in 0..{DOMAIN_MAX} on Linux, '
                      f'got {value}')
    return value


def domain_choice(text, environ):
    """(an int or AUTO, where it comes from) of --domain-id `text`: the option when given
    ('--domain-id', or 'auto'), else the environment's ROS_DOMAIN_ID when set and not
    empty ('from ROS_DOMAIN_ID'), else AUTO ('auto'). Refused in one line naming the
    source when the value is not a valid domain."""
    if text is not None:
        value = parse_domain_id(text)
        return value, (AUTO if value == AUTO else '--domain-id')
    given = environ.get('ROS_DOMAIN_ID', '').strip()
    if not given:
        return AUTO, AUTO
    try:
        value = int(given)
    except ValueError:
        value = None
    if value is None or not 0 <= value <= DOMAIN_MAX:
        raise Refused(f'ROS_DOMAIN_ID (environment): expected an integer in 0..{DOMAIN_MAX} '
                      f'on Linux, got {given!r}; unset it, or pass --domain-id')
    return value, 'from ROS_DOMAIN_ID'


def discovery_choice(environ):
    """(ROS_AUTOMATIC_DISCOVERY_RANGE of the run's graph, where it comes from): the
    environment's when set ('from ROS_AUTOMATIC_DISCOVERY_RANGE'; 'default' when it is
    scripts/env.sh's default, DISCOVERY_DEFAULTED_ENV), else DEFAULT_DISCOVERY
    ('default'). Refused in one line for a value rmw does not know."""
    given = environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip()
    if not given:
        return DEFAULT_DISCOVERY, 'default'
    if given.upper() not in DISCOVERY_RANGES:
        raise Refused(f'ROS_AUTOMATIC_DISCOVERY_RANGE (environment): expected one of '
                      f'{", ".join(DISCOVERY_RANGES)}, got {given!r}')
    if environ.get(DISCOVERY_DEFAULTED_ENV, '') == given:
        return given.upper(), 'default'
    return given.upper(), 'from ROS_AUTOMATIC_DISCOVERY_RANGE'


def parse_domain_range(text, source='--domain-range'):
    """(base, span) of 'BASE:SPAN': the domains BASE .. BASE+SPAN-1, all in 0..DOMAIN_MAX
    (ValueError naming `source` else)."""
    try:
        base, span = (int(v) for v in str(text).split(':'))
    except ValueError:
        raise ValueError(f'{source} must be BASE:SPAN, got {text!r}') from None
    if not (0 <= base and span >= 1 and base + span - 1 <= DOMAIN_MAX):
        raise ValueError(f'{source} {text!r}: the domains must lie in 0..{DOMAIN_MAX}')
    return base, span


# --- Locks ---
class Lock:
    """An flock held on an open file until `release()` or the end of the process."""

    def __init__(self, path, fd):
        self.path = path
        self._fd = fd
        self.created = False   # whether taking the lock created the file

    def release(self):
        if self._fd is not None:
            os.close(self._fd)  # closing the file releases the lock
            self._fd = None


def try_lock(path, holder):
    """(Lock, '') when the exclusive lock of file `path` is taken (its text is then
    `holder`), else (None, the holder's text). Refused in one line when the lock file
    cannot be opened (a folder, a symbolic link, a read-only file system, ...)."""
    created = not os.path.lexists(path)
    try:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        except PermissionError:  # another user's lock file: lockable read-only
            if created:   # none there: the folder refuses it (immutable, read-only)
                raise
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError as error:
        what = ('a symbolic link' if os.path.islink(path)
                else 'a folder' if os.path.isdir(path) else error.strerror)
        raise Refused(f'lock file {path}: cannot be opened: {what}') from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        with open(path, encoding='utf-8', errors='replace') as stream:
            text = stream.read(1000).strip()
        os.close(fd)
        return None, text or 'another process'
    try:
        os.ftruncate(fd, 0)
        os.write(fd, holder.encode())
    except OSError:
        pass  # read-only: the lock holds all the same
    lock = Lock(path, fd)
    lock.created = created
    return lock, ''


def holder_text(what):
    return f'pid {os.getpid()}, {what}'


# What a run writes in its folder <out>/<name> (it replaces `bag` and the files; adds to
# the folders): none of them may be a symbolic link, which would lead the run to write or
# delete outside its folder; each, if there, is a folder or a regular file as the run
# makes it (a FIFO as scenario.yaml would block the run's write).
RUN_FOLDERS = ('bag', 'logs', 'ros-log', 'launch')
RUN_FILES = ('scenario.yaml', FOLDER_LOCK)
RUN_ENTRIES = RUN_FOLDERS + RUN_FILES


def check_run_folder(folder, entries=RUN_ENTRIES):
    """Refused unless `folder` is a real folder (or does not exist yet) in which none of
    `entries` is a symbolic link, and each is the kind the run makes (RUN_FOLDERS
    folders, RUN_FILES regular files): a run writes only inside its own folder."""
    if os.path.islink(folder):
        raise Refused(f'output folder {folder} is a symbolic link (to '
                      f'{os.readlink(folder)}): a run replaces what its folder holds, so '
                      'it must be a folder of its own; choose another --out or --name')
    if os.path.lexists(folder) and not os.path.isdir(folder):
        raise Refused(f'output folder {folder} exists and is not a folder')
    for entry in entries:
        path = os.path.join(folder, entry)
        if os.path.islink(path):
            raise Refused(f'output folder {folder}: {entry} is a symbolic link (to '
                          f'{os.readlink(path)}): the run would replace what it points '
                          'to; remove it or choose another --out or --name')
        if not os.path.lexists(path):
            continue
        kind = os.path.isdir(path) if entry in RUN_FOLDERS else os.path.isfile(path)
        if not kind:
            raise Refused(f'output folder {folder}: {entry} is not a '
                          f'{"folder" if entry in RUN_FOLDERS else "regular file"}: the '
                          'run would replace it; remove it or choose another --out or '
                          '--name')


class FolderClaim(Lock):
    """The lock of a run's folder, which knows what the claim created (`abandon`)."""

    def __init__(self, lock, created_dirs):
        super().__init__(lock.path, lock._fd)
        self.created = lock.created
        self.created_dirs = created_dirs   # the folders made for the claim, deepest first

    def abandon(self):
        """After a refusal: release the lock and remove what the claim created (the lock
        file, the folders made for it when they are empty), so a refused run leaves
        nothing behind."""
        self.release()
        try:
            if self.created:
                os.remove(self.path)
            for folder in self.created_dirs:
                os.rmdir(folder)
        except OSError:
            pass  # something else was put there meanwhile: it stays


def claim_folder(folder):
    """The lock of output folder `folder` (created if missing) as a FolderClaim;
    Refused when another run holds it, when it is (or holds) a symbolic link that the run
    would write through (check_run_folder), or when it cannot be created or written."""
    check_run_folder(folder)
    missing = []
    parent = os.path.abspath(folder)
    while not os.path.lexists(parent):
        missing.append(parent)
        parent = os.path.dirname(parent)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise Refused(f'output folder {folder}: cannot be created: {error.strerror}'
                      + (f' ({error.filename})' if error.filename
                         and error.filename != folder else '')) from None
    try:
        lock, holder = try_lock(os.path.join(folder, FOLDER_LOCK),
                                holder_text(f'folder {folder}'))
    except Refused:
        for made in missing:
            try:
                os.rmdir(made)
            except OSError:
                break
        raise
    if lock is None:
        raise Refused(f'output folder {folder} is in use by another run ({holder}): '
                      'choose another --out or --name, or wait for it to end')
    return FolderClaim(lock, missing)


def previous_folder(folder):
    """Where `keep_previous` moves `folder`: runs/latest -> runs/previous, X -> X.previous."""
    folder = os.path.abspath(folder)
    if os.path.basename(folder) == 'latest':
        return os.path.join(os.path.dirname(folder), 'previous')
    return folder + '.previous'


def keep_previous(claim, folder):
    """Before a run replaces what output folder `folder` holds (its claim `claim`, a
    FolderClaim, is held): when it holds more than its lock file, move it whole to
    `previous_folder(folder)` (deleting the one kept there before) and claim a new,
    empty `folder`. Returns (the claim to hold from now on, the line that says so, or
    '' when nothing was there). Refused when the previous folder is in use by a run."""
    if not set(os.listdir(folder)) - {FOLDER_LOCK}:
        return claim, ''
    previous = previous_folder(folder)
    replaced = os.path.lexists(previous)
    try:
        if replaced:
            old = claim_folder(previous)   # Refused while a run writes there
            shutil.rmtree(previous)
            old.release()
        os.rename(folder, previous)
    except OSError as error:
        raise Refused(f'{folder}: the previous results cannot be moved to {previous}: '
                      f'{error.strerror}') from None
    new = claim_folder(folder)
    claim.release()
    return new, (f'{folder}: the previous results there were moved to {previous}'
                 + (' (replacing the ones kept before)' if replaced else ''))


def replacing_note(run_dir):
    """The line that says a run into `run_dir` replaces the run there ('' if none)."""
    if not os.path.isfile(os.path.join(run_dir, RUN_FILES[0])):
        return ''
    return (f'{run_dir}: replacing the previous run there (with --name NAME a run goes to '
            'runs/NAME/ instead)')


def domain_lock_path(domain_id):
    """The machine-wide lock file of ROS_DOMAIN_ID `domain_id`."""
    return os.path.join(tempfile.gettempdir(), f'auv-ros-domain-{int(domain_id)}.lock')


def claim_domain(domain_id, folder):
    """(Lock, '') of the domain for a run into `folder`, or (None, the holder's text)."""
    return try_lock(domain_lock_path(domain_id), holder_text(f'folder {folder}'))


# --- What discovery shows on a domain ---
def foreign_publishers(node, namespace):
    """{topic: node names} of the graph's single-publisher topics (/clock among them)
    that a participant publishes, as `node` has discovered them so far (the runner's
    node publishes none of them)."""
    return over_limit(publishers_by_topic(node, graph_topic_names(namespace)), limit=0)


def other_nodes(node):
    """The fully qualified names of the ROS nodes on `node`'s domain other than itself."""
    names = sorted(f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces())
    own = node.get_fully_qualified_name()
    if own in names:
        names.remove(own)  # one entry is this node (another of the same name stays)
    return names


def refusal_for(domain_id, found):
    """The refusal's line for publishers `found` ({topic: node names}) on `domain_id`:
    each node with the topics it publishes."""
    by_node = {}
    for topic, names in sorted(found.items()):
        for name in dict.fromkeys(names):
            by_node.setdefault(name, []).append(topic)
    what = '; '.join(f'{name} publishes {", ".join(topics)}'
                     for name, topics in sorted(by_node.items()))
    return (f'ROS_DOMAIN_ID {domain_id} is in use: {what} (another graph or a process left '
            f'running; pass another --domain-id, or --domain-id {AUTO})')


def own_domain(domain_id, domain_range, discovery_time, folder, supervisor_for,
               interrupted=lambda: False):
    """Claim a domain for a run into `folder`: (supervisor, lock, domain id).

    `supervisor_for(d)` makes the runner's node on domain d (an object with `.node`,
    `.spin(seconds)` and `.close()`); it waits `discovery_time` s on it. A given domain
    is refused (Refused) when a participant publishes the graph's topics there, or when
    another run holds its lock; AUTO takes the first domain of `domain_range`
    ((base, span)) whose lock is free and where discovery shows no other node."""
    if domain_id != AUTO:
        supervisor = supervisor_for(domain_id)
        try:
            supervisor.spin(discovery_time)
            found = foreign_publishers(supervisor.node, supervisor.node.get_namespace())
            if found:
                raise Refused(refusal_for(domain_id, found))
            lock, holder = claim_domain(domain_id, folder)
            if lock is None:
                raise Refused(f'ROS_DOMAIN_ID {domain_id} is in use by another run '
                              f'({holder}): pass another --domain-id, or --domain-id {AUTO}')
        except BaseException:
            supervisor.close()
            raise
        return supervisor, lock, domain_id
    base, span = domain_range
    busy = []
    for candidate in range(base, base + span):
        if interrupted():
            raise Refused('stopped by a signal while looking for a free ROS_DOMAIN_ID')
        lock, holder = claim_domain(candidate, folder)
        if lock is None:
            busy.append(f'{candidate} held by another run ({holder})')
            continue
        supervisor = supervisor_for(candidate)
        try:
            supervisor.spin(discovery_time)
            nodes = other_nodes(supervisor.node)
            found = foreign_publishers(supervisor.node, supervisor.node.get_namespace())
            if not nodes and not found:
                return supervisor, lock, candidate
        except BaseException:
            supervisor.close()
            lock.release()
            raise
        supervisor.close()
        lock.release()
        publishers = sorted({n for names in found.values() for n in names} - set(nodes))
        busy.append(f'{candidate} has {", ".join(nodes + publishers)}')
    shown = '; '.join(busy[:BUSY_SHOWN]) + (
        f'; {len(busy) - BUSY_SHOWN} more' if len(busy) > BUSY_SHOWN else '')
    raise Refused(f'--domain-id {AUTO}: no free ROS_DOMAIN_ID in {base}..{base + span - 1} '
                  f'({len(busy)} in use: {shown})')
