//! A training run's hold on its output folder (`.btc-train.lock` there) or on one job's files
//! (`STEM.lock`), so that two runs cannot write the same policies and logs at once, on one machine
//! or on the nodes of a cluster that share the folder.
//!
//! A lock file says who holds it: the process (pid and the kernel's start time of it), the host,
//! the host's boot id and, under Slurm, the job and how often Slurm has restarted it. It is written
//! whole before it appears (a hard link of a finished file), so it is never seen empty; where the
//! filesystem has no hard links it is created in place and then filled, and a lock that is empty or
//! cut short is taken for one being written until [`WRITING`] has passed since it changed. While it is
//! held its modification time is renewed every [`LEASE_RENEWAL`]: that is its lease. A lock found
//! in place is **stale**, and taken over, when
//! - it cannot be read as a lock (empty, cut short, another format) and has not changed for
//!   [`WRITING`] (a btc before 2026-12-17 wrote
//!   its pid alone, which is judged as that btc judged it, by the pid on this host);
//! - it is this Slurm job's, written before Slurm requeued the job (Slurm runs a job once at a time);
//! - it is this host's and this boot's, and its process no longer runs (no such pid, or the pid now
//!   belongs to a process started at another time);
//! - it is this host's from an earlier boot;
//! - it is another host's (whose processes this host cannot see) and its lease has not been renewed
//!   for [`LEASE`].
//!
//! Otherwise it is held, and taking it is an error that names the holder.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, SystemTime};

/// How long a lock of another host stays held without renewal.
pub const LEASE: Duration = Duration::from_secs(600);
/// How often a held lock's lease is renewed.
pub const LEASE_RENEWAL: Duration = Duration::from_secs(60);
/// How long an unreadable lock may be one that its writer is still filling (a filesystem without
/// hard links creates the file before its text is in it).
pub const WRITING: Duration = Duration::from_secs(10);

const MAGIC: &str = "btc-lock 1";

/// A held lock: removed when dropped, its lease renewed meanwhile.
pub struct OutLock {
    path: PathBuf,
    renewal: Option<(mpsc::Sender<()>, std::thread::JoinHandle<()>)>,
}

/// Who holds a lock, as its file says.
#[derive(Debug, Clone, PartialEq)]
struct Holder {
    pid: u32,
    /// The kernel's start time of the process (clock ticks since boot), where there is /proc.
    start: Option<u64>,
    host: String,
    boot: String,
    /// `SLURM_JOB_ID` and `SLURM_RESTART_COUNT` (0 before the first requeue).
    slurm: Option<(String, u64)>,
}

impl Holder {
    /// This process.
    fn me() -> Holder {
        let pid = std::process::id();
        let slurm = std::env::var("SLURM_JOB_ID").ok().map(|job| {
            let restarts = std::env::var("SLURM_RESTART_COUNT")
                .ok()
                .and_then(|r| r.trim().parse().ok())
                .unwrap_or(0);
            (job.trim().to_string(), restarts)
        });
        Holder {
            pid,
            start: process_start(pid),
            host: host(),
            boot: boot_id(),
            slurm,
        }
    }

    fn text(&self) -> String {
        let mut s = format!(
            "{MAGIC}\npid {}\nstart {}\nhost {}\nboot {}\n",
            self.pid,
            self.start.map_or("-".to_string(), |t| t.to_string()),
            self.host,
            self.boot
        );
        if let Some((job, restarts)) = &self.slurm {
            s.push_str(&format!("slurm {job} {restarts}\n"));
        }
        s
    }

    fn parse(text: &str) -> Option<Holder> {
        let mut lines = text.lines();
        if lines.next()? != MAGIC {
            return None;
        }
        let mut field = |key: &str| -> Option<String> {
            let line = lines.next()?;
            let value = line.strip_prefix(key)?.strip_prefix(' ')?;
            Some(value.to_string())
        };
        let pid = field("pid")?.parse().ok()?;
        let start = match field("start")?.as_str() {
            "-" => None,
            t => Some(t.parse().ok()?),
        };
        let host = field("host")?;
        let boot = field("boot")?;
        let slurm = match field("slurm") {
            None => None,
            Some(v) => {
                let (job, restarts) = v.split_once(' ')?;
                Some((job.to_string(), restarts.parse().ok()?))
            }
        };
        (!host.is_empty() && !boot.is_empty()).then_some(Holder {
            pid,
            start,
            host,
            boot,
            slurm,
        })
    }

    fn describe(&self) -> String {
        let mut s = format!("process {} on host `{}`", self.pid, self.host);
        if let Some((job, _)) = &self.slurm {
            s.push_str(&format!(", Slurm job {job}"));
        }
        s
    }
}

/// What a lock found in place is.
#[derive(Debug, PartialEq)]
enum Verdict {
    Held(String),
    /// Unreadable, but young enough to be one still being written: look again.
    BeingWritten,
    Stale(String),
}

/// The rule of the module's documentation: `found` is the lock's text, `age` how long ago its lease
/// was last renewed, `me` who asks, `runs` whether a pid of this host runs and when it started.
fn judge(
    found: Option<&str>,
    age: Duration,
    me: &Holder,
    runs: impl Fn(u32) -> Option<Option<u64>>,
) -> Verdict {
    // A btc before 2026-12-17 wrote its pid alone, and judged it on this host: so is it judged.
    let legacy = |text: &str| {
        let pid = text.trim().parse().ok()?;
        Some(Holder {
            pid,
            start: None,
            slurm: None,
            ..me.clone()
        })
    };
    let Some(holder) = found.and_then(|t| Holder::parse(t).or_else(|| legacy(t))) else {
        if age < WRITING {
            return Verdict::BeingWritten;
        }
        return Verdict::Stale(format!(
            "it is empty or not a lock file, unchanged for {} s",
            age.as_secs()
        ));
    };
    if let (Some((job, then)), Some((my_job, now))) = (&holder.slurm, &me.slurm) {
        if job == my_job && then < now {
            return Verdict::Stale(format!(
                "it was written by Slurm job {job} before its requeue (run {then}; this is run {now})"
            ));
        }
    }
    if holder.host == me.host && holder.host != UNKNOWN_HOST {
        if holder.boot != me.boot {
            return Verdict::Stale(format!(
                "host `{}` has restarted since process {} wrote it",
                holder.host, holder.pid
            ));
        }
        return match runs(holder.pid) {
            None => Verdict::Stale(format!("process {} no longer runs", holder.pid)),
            Some(start) if holder.start.is_some() && start.is_some() && start != holder.start => {
                Verdict::Stale(format!(
                    "process {} no longer runs (the pid now belongs to another process)",
                    holder.pid
                ))
            }
            Some(_) => Verdict::Held(holder.describe()),
        };
    }
    if age >= LEASE {
        return Verdict::Stale(format!(
            "{} has not renewed it for {} s (its lease is {} s)",
            holder.describe(),
            age.as_secs(),
            LEASE.as_secs()
        ));
    }
    Verdict::Held(format!(
        "{}, its lease renewed {} s ago (it lapses after {} s without renewal)",
        holder.describe(),
        age.as_secs(),
        LEASE.as_secs()
    ))
}

/// Removes the temporary files a killed writer left in `dir` (`.NAME.tmpPID`, as
/// [`crate::files::AtomicFile`] names them) whose NAME begins with one of `stems` and a dot: the caller
/// holds the locks of those stems, so whoever wrote them is gone. Says what it removed on stderr;
/// returns how many.
pub fn remove_stale_temps(dir: &Path, stems: &[String]) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(rest) = name.strip_prefix('.') else {
            continue;
        };
        let Some((target, pid)) = rest.rsplit_once(".tmp") else {
            continue;
        };
        if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        let ours = stems.iter().any(|s| {
            target.len() > s.len()
                && target.starts_with(s.as_str())
                && target.as_bytes()[s.len()] == b'.'
        });
        if ours
            && e.file_type().is_ok_and(|t| t.is_file())
            && std::fs::remove_file(e.path()).is_ok()
        {
            eprintln!(
                "note: removed `{}`, left by a run that was stopped",
                e.path().display()
            );
            removed += 1;
        }
    }
    removed
}

impl OutLock {
    /// Takes the lock `name` in `dir`, taking over a stale one (saying why on stderr).
    pub fn take(dir: &Path, name: &str) -> Result<OutLock, String> {
        let path = dir.join(name);
        let me = Holder::me();
        let text = me.text();
        let mut takeovers = 0;
        let started = std::time::Instant::now();
        while takeovers < 3 {
            match place(dir, &path, text.as_bytes(), |from, to| {
                std::fs::hard_link(from, to)
            }) {
                Ok(()) => return Ok(OutLock::held(path)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let (found, age) = read_lock(&path);
                    match judge(found.as_deref(), age, &me, process_runs) {
                        // Its writer fills it within moments; past twice the wait, judged as stale.
                        Verdict::BeingWritten if started.elapsed() < 2 * WRITING => {
                            std::thread::sleep(Duration::from_millis(50));
                        }
                        Verdict::BeingWritten => {
                            return Err(format!(
                                "the lock `{}` stays unreadable yet keeps changing; remove it if no `btc train` runs on `{}`",
                                path.display(),
                                dir.display()
                            ));
                        }
                        Verdict::Held(who) => {
                            return Err(format!(
                                "`{}` is in use by another `btc train` ({who}; lock `{}`); wait for it to finish, or train into another `--out`",
                                dir.display(),
                                path.display()
                            ));
                        }
                        Verdict::Stale(why) => {
                            takeovers += 1;
                            eprintln!(
                                "note: taking over the stale lock `{}`: {why}",
                                path.display()
                            );
                            match std::fs::remove_file(&path) {
                                Ok(()) => {}
                                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                                Err(e) => {
                                    return Err(format!(
                                        "cannot remove the stale lock `{}`: {e}",
                                        path.display()
                                    ))
                                }
                            }
                        }
                    }
                }
                Err(e) => return Err(format!("cannot create `{}`: {e}", path.display())),
            }
        }
        Err(format!(
            "cannot take the lock `{}`: other processes keep taking it",
            path.display()
        ))
    }

    fn held(path: PathBuf) -> OutLock {
        let (stop, stopped) = mpsc::channel::<()>();
        let renewed = path.clone();
        let thread = std::thread::Builder::new()
            .name("btc-lock-lease".into())
            .spawn(move || {
                while let Err(mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(LEASE_RENEWAL)
                {
                    // A lease that cannot be renewed lapses; the run goes on (its files are its own
                    // as long as no other host takes the lock over).
                    if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&renewed) {
                        let _ = f.set_modified(SystemTime::now());
                    }
                }
            })
            .ok();
        OutLock {
            path,
            renewal: thread.map(|t| (stop, t)),
        }
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        if let Some((stop, thread)) = self.renewal.take() {
            drop(stop);
            let _ = thread.join();
        }
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Puts a lock with `bytes` at `path` unless one is there (`AlreadyExists`): written whole into a
/// file of this process's own, then linked into place, which fails where `path` exists, on NFS too.
/// Where the filesystem has no hard links (`link` fails otherwise), created in place and then
/// filled, which [`judge`] allows for.
fn place(
    dir: &Path,
    path: &Path,
    bytes: &[u8],
    link: impl Fn(&Path, &Path) -> std::io::Result<()>,
) -> std::io::Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    let linked = link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(e),
        Err(_) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)?;
            f.write_all(bytes)
        }
        Ok(()) => Ok(()),
    }
}

/// A lock file's text (`None` where it is not a small regular file of UTF-8) and the time since it
/// was last renewed.
fn read_lock(path: &Path) -> (Option<String>, Duration) {
    let Ok(meta) = std::fs::metadata(path) else {
        return (None, Duration::ZERO);
    };
    let age = meta
        .modified()
        .ok()
        .and_then(|m| SystemTime::now().duration_since(m).ok())
        .unwrap_or(Duration::ZERO);
    let text = crate::files::read_raw(path, crate::files::Kind::Lock)
        .ok()
        .and_then(|b| String::from_utf8(b).ok());
    (text, age)
}

const UNKNOWN_HOST: &str = "unknown";

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().replace(char::is_whitespace, "_"))
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| UNKNOWN_HOST.to_string())
}

fn boot_id() -> String {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .ok()
        .map(|b| b.trim().to_string())
        .filter(|b| !b.is_empty() && !b.contains(char::is_whitespace))
        .unwrap_or_else(|| "-".to_string())
}

/// Whether process `pid` of this host runs (`Some`) and when it started, as far as /proc tells;
/// without /proc every pid counts as running.
fn process_runs(pid: u32) -> Option<Option<u64>> {
    if !Path::new("/proc/self").exists() {
        return Some(None);
    }
    Path::new(&format!("/proc/{pid}"))
        .exists()
        .then(|| process_start(pid))
}

/// Field 22 of `/proc/PID/stat`, the process's start time after boot; the command name before it
/// is in parentheses and may hold spaces, so fields count from the last `)`.
fn process_start(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_the_held_stems_temporary_files_are_removed() {
        let dir = std::env::temp_dir().join(format!("btc-stale-temps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = [
            (".chase_cow.nr_ee.r1.btp.tmp123", false),
            (".chase_cow.nr_ee.r1.ckpt.tmp9", false),
            (".chase_cow.nr_ee.r10.btp.tmp5", true),
            (".chase_cow.nr_ee.r1.btp.tmp", true),
            (".chase_cow.nr_ee.r1.btp.tmpx1", true),
            ("chase_cow.nr_ee.r1.btp", true),
            (".other.standard.csv.tmp7", true),
        ];
        for (f, _) in files {
            std::fs::write(dir.join(f), b"x").unwrap();
        }
        assert_eq!(
            remove_stale_temps(&dir, &["chase_cow.nr_ee.r1".to_string()]),
            2
        );
        for (f, kept) in files {
            assert_eq!(dir.join(f).exists(), kept, "{f}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    use super::*;

    fn me() -> Holder {
        Holder {
            pid: 10,
            start: Some(500),
            host: "node-a".into(),
            boot: "boot-1".into(),
            slurm: None,
        }
    }

    fn lock(h: &Holder) -> String {
        h.text()
    }

    #[test]
    fn a_lock_reads_back_as_written() {
        let mut h = me();
        assert_eq!(Holder::parse(&h.text()), Some(h.clone()));
        h.slurm = Some(("77".into(), 2));
        h.start = None;
        assert_eq!(Holder::parse(&h.text()), Some(h));
    }

    #[test]
    fn each_rule_of_the_module() {
        let fresh = Duration::from_secs(5);
        let old = LEASE + Duration::from_secs(1);
        let gone = |_| None;
        let at = |t| move |_| Some(Some(t));
        let other = Holder { pid: 20, ..me() };
        let stale = |v: Verdict| matches!(v, Verdict::Stale(_));
        // Unreadable locks: perhaps being written while young, stale once they have not changed.
        let settled = WRITING + Duration::from_secs(1);
        for text in ["", "btc-lock 1\npid", "12x\n", "btc-lock 1\npid x\n"] {
            assert!(
                stale(judge(Some(text), settled, &me(), at(500))),
                "{text:?}"
            );
            let young = judge(Some(text), fresh, &me(), at(500));
            assert_eq!(young, Verdict::BeingWritten, "{text:?}");
        }
        assert!(stale(judge(None, settled, &me(), at(500))));
        // An older btc's lock, its pid alone: judged on this host.
        assert!(!stale(judge(Some("20\n"), fresh, &me(), at(500))));
        assert!(stale(judge(Some("20\n"), fresh, &me(), gone)));
        // This host: by the process, whatever the lease.
        assert!(!stale(judge(Some(&lock(&other)), old, &me(), at(500))));
        assert!(stale(judge(Some(&lock(&other)), fresh, &me(), gone)));
        assert!(stale(judge(Some(&lock(&other)), fresh, &me(), at(501))));
        let rebooted = Holder {
            boot: "boot-0".into(),
            ..other.clone()
        };
        assert!(stale(judge(Some(&lock(&rebooted)), fresh, &me(), at(500))));
        // Another host: by the lease, never by a pid of this host.
        let away = Holder {
            host: "node-b".into(),
            ..other.clone()
        };
        assert!(!stale(judge(Some(&lock(&away)), fresh, &me(), gone)));
        assert!(stale(judge(Some(&lock(&away)), old, &me(), at(500))));
        // Slurm: the same job's run before a requeue, on any host.
        let before = Holder {
            slurm: Some(("9".into(), 0)),
            ..away.clone()
        };
        let requeued = Holder {
            slurm: Some(("9".into(), 1)),
            ..me()
        };
        assert!(stale(judge(
            Some(&lock(&before)),
            fresh,
            &requeued,
            at(500)
        )));
        let elsewhere = Holder {
            slurm: Some(("8".into(), 0)),
            ..me()
        };
        assert!(!stale(judge(
            Some(&lock(&before)),
            fresh,
            &elsewhere,
            at(500)
        )));
        let same_run = Holder {
            slurm: Some(("9".into(), 0)),
            ..me()
        };
        assert!(!stale(judge(
            Some(&lock(&before)),
            fresh,
            &same_run,
            at(500)
        )));
    }

    #[test]
    fn without_hard_links_the_lock_is_written_in_place_and_a_second_taker_waits_for_its_text() {
        let dir = std::env::temp_dir().join(format!("btc-lock-nolink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.lock");
        let _ = std::fs::remove_file(&path);
        let no_links = |_: &Path, _: &Path| -> std::io::Result<()> {
            Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
        };
        let text = Holder::me().text();
        place(&dir, &path, text.as_bytes(), no_links).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        let e = place(&dir, &path, text.as_bytes(), no_links).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        // Found empty, as a writer without hard links leaves it for a moment: not taken over,
        // and held once its text is in.
        std::fs::write(&path, "").unwrap();
        let filler = {
            let (path, text) = (path.clone(), text.clone());
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(300));
                std::fs::write(&path, text).unwrap();
            })
        };
        let e = OutLock::take(&dir, "x.lock")
            .err()
            .expect("held by this process");
        assert!(e.contains("in use by another"), "{e}");
        filler.join().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn this_process_runs_since_its_start() {
        let me = Holder::me();
        assert_eq!(process_runs(me.pid), Some(me.start));
    }
}
