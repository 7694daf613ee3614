//! A live view of a ticking tree for Groot2 and other monitors: BehaviorTree.CPP v4's Groot2
//! protocol (`groot2_protocol.h`, `Groot2Publisher`) served on two TCP ports, a request-reply
//! socket on PORT and a publisher socket on PORT + 1, both ZeroMQ on the wire ([`zmtp`]).
//!
//! What is served is whatever the ticking side last [`Groot2::publish`]ed: the tree's XML, its
//! 16-byte identity, the status buffer (3 bytes a node: uid, little-endian, then its status) and
//! the blackboards by name. Requests are answered from the connection's own thread, so a client
//! never waits for a tick and a tick never waits for a client: publishing only swaps bytes under a
//! lock no reply holds while it writes to a socket. A request that comes before the first tree is
//! published waits for it: BT.CPP's publisher is made with its tree, so no client of it ever sees
//! a server without one (a run loading its policies takes seconds before its first tick).

pub mod msgpack;
pub mod zmtp;

use serde_json::Value;
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use zmtp::{Connection, SocketType};

/// BehaviorTree.CPP's `kProtocolID`.
pub const PROTOCOL_ID: u8 = 2;

/// Groot2Publisher's default port (its publisher socket takes the next one).
pub const DEFAULT_PORT: u16 = 1667;

/// The most clients connected at once; one past it is dropped as it connects.
pub const MAX_CLIENTS: usize = 64;

/// What the server answers with.
#[derive(Clone, Debug, Default)]
pub struct State {
    /// The tree identity each reply header carries (BT.CPP: a random UUID per tree).
    pub uuid: [u8; 16],
    /// The FULLTREE reply.
    pub xml: String,
    /// The STATUS reply.
    pub status: Vec<u8>,
    /// Each blackboard a BLACKBOARD request may name, by the name it answers to.
    pub blackboards: Vec<(String, Value)>,
}

struct Shared {
    state: Mutex<State>,
    /// Notified when a tree is published and when the server closes.
    published: Condvar,
    /// Requests answered so far (with an error or not).
    answered: AtomicU64,
    /// REP connections open now.
    clients: AtomicUsize,
    closing: AtomicBool,
    /// Every connection open, by number, so that closing the server drops them.
    open: Mutex<std::collections::HashMap<u64, Connection>>,
    opened: AtomicU64,
}

/// How a run is served live: the server, the ticks a second (0: as fast as the run goes) and
/// when the first tick may start.
#[derive(Clone, Debug)]
pub struct Live {
    pub server: Arc<Groot2>,
    pub tick_rate: f64,
    pub start: Start,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    AtOnce,
    /// When a client's first request has been answered.
    OnFirstRequest,
}

/// A running Groot2 server; dropping it closes both ports and every connection.
pub struct Groot2 {
    shared: Arc<Shared>,
    port: u16,
    wake: Vec<std::net::SocketAddr>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for Groot2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Groot2 {{ port: {} }}", self.port)
    }
}

impl Groot2 {
    /// Binds PORT (request-reply) and PORT + 1 (publisher) on every interface, as
    /// Groot2Publisher does, and starts answering.
    pub fn serve(port: u16) -> Result<Groot2, String> {
        let Some(pub_port) = port.checked_add(1) else {
            return Err(format!(
                "port {port}: the Groot2 protocol also needs PORT + 1, past the last port (65535): give a lower one"
            ));
        };
        let bind = |p: u16| {
            TcpListener::bind(("0.0.0.0", p)).map_err(|e| {
                format!("cannot serve the Groot2 protocol on port {p}: {e} (give another port: PORT and PORT + 1 are both used)")
            })
        };
        let (rep, publ) = (bind(port)?, bind(pub_port)?);
        let shared = Arc::new(Shared {
            state: Mutex::new(State::default()),
            published: Condvar::new(),
            answered: AtomicU64::new(0),
            clients: AtomicUsize::new(0),
            closing: AtomicBool::new(false),
            open: Mutex::new(Default::default()),
            opened: AtomicU64::new(0),
        });
        let mut wake = Vec::new();
        let mut threads = Vec::new();
        for (listener, ty) in [(rep, SocketType::Rep), (publ, SocketType::Pub)] {
            let at = listener
                .local_addr()
                .map_err(|e| format!("cannot serve the Groot2 protocol: {e}"))?;
            wake.push(std::net::SocketAddr::from(([127, 0, 0, 1], at.port())));
            let shared = shared.clone();
            threads.push(std::thread::spawn(move || {
                accept_loop(listener, ty, shared)
            }));
        }
        Ok(Groot2 {
            shared,
            port,
            wake,
            threads,
        })
    }

    pub fn port(&self) -> u16 {
        self.port
    }

    /// Replaces what is served, under the lock the replies read it with.
    pub fn publish(&self, update: impl FnOnce(&mut State)) {
        let mut s = self.shared.state.lock().unwrap_or_else(|e| e.into_inner());
        update(&mut s);
        self.shared.published.notify_all();
    }

    /// Whether a client is connected to the request-reply port now.
    pub fn watched(&self) -> bool {
        self.shared.clients.load(Ordering::Relaxed) > 0
    }

    /// How many requests have been answered so far.
    pub fn answered(&self) -> u64 {
        self.shared.answered.load(Ordering::Relaxed)
    }

    /// Waits until a request has been answered, or `stop` says to give up (polled every 50 ms).
    pub fn wait_for_request(&self, stop: impl Fn() -> bool) -> bool {
        while self.answered() == 0 {
            if stop() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        true
    }
}

impl Drop for Groot2 {
    fn drop(&mut self) {
        self.shared.closing.store(true, Ordering::SeqCst);
        {
            let _held = self.shared.state.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.published.notify_all();
        }
        // The accept loops wake on a connection of our own, see `closing`, and return.
        for a in &self.wake {
            let _ = TcpStream::connect_timeout(a, Duration::from_secs(1));
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        let open = self.shared.open.lock().unwrap_or_else(|e| e.into_inner());
        open.values().for_each(Connection::shutdown);
    }
}

fn accept_loop(listener: TcpListener, ty: SocketType, shared: Arc<Shared>) {
    let live = Arc::new(AtomicUsize::new(0));
    for stream in listener.incoming() {
        if shared.closing.load(Ordering::SeqCst) {
            return;
        }
        let Ok(stream) = stream else { continue };
        if live.load(Ordering::SeqCst) >= MAX_CLIENTS {
            continue;
        }
        live.fetch_add(1, Ordering::SeqCst);
        let (shared, live) = (shared.clone(), live.clone());
        std::thread::spawn(move || {
            if let Ok(conn) = Connection::accept(stream, ty) {
                let id = shared.opened.fetch_add(1, Ordering::SeqCst);
                if let Ok(c) = conn.try_clone() {
                    let mut open = shared.open.lock().unwrap_or_else(|e| e.into_inner());
                    open.insert(id, c);
                }
                match ty {
                    SocketType::Rep => {
                        shared.clients.fetch_add(1, Ordering::SeqCst);
                        serve_requests(conn, &shared);
                        shared.clients.fetch_sub(1, Ordering::SeqCst);
                    }
                    SocketType::Pub => drain(conn),
                }
                let mut open = shared.open.lock().unwrap_or_else(|e| e.into_inner());
                open.remove(&id);
            }
            live.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

/// A subscriber's messages (its subscriptions) are read and dropped: nothing is published, as
/// Groot2Publisher publishes only breakpoint notifications.
fn drain(mut conn: Connection) {
    while conn.receive().is_ok() {}
}

fn serve_requests(mut conn: Connection, shared: &Shared) {
    while let Ok(parts) = conn.receive() {
        if shared.closing.load(Ordering::SeqCst) {
            return;
        }
        let (mut reply, body) = zmtp::split_envelope(parts);
        let mut state = shared.state.lock().unwrap_or_else(|e| e.into_inner());
        while state.xml.is_empty() && !shared.closing.load(Ordering::SeqCst) {
            state = shared
                .published
                .wait(state)
                .unwrap_or_else(|e| e.into_inner());
        }
        if shared.closing.load(Ordering::SeqCst) {
            return;
        }
        let answered = answer(&body, &state);
        drop(state);
        reply.extend(answered);
        shared.answered.fetch_add(1, Ordering::SeqCst);
        if conn.send(&reply).is_err() {
            return;
        }
    }
}

fn error(message: &str) -> Vec<Vec<u8>> {
    vec![b"error".to_vec(), message.as_bytes().to_vec()]
}

/// The reply to one request, as Groot2Publisher (BT.CPP 4.8) replies: the request's header with
/// the tree's identity after it, then the payload; `error` and a reason otherwise.
pub fn answer(body: &[Vec<u8>], state: &State) -> Vec<Vec<u8>> {
    let Some(head) = body.first().filter(|h| h.len() == 6) else {
        return error("wrong request header");
    };
    let kind = head[1];
    let mut reply_head = head.clone();
    reply_head[0] = PROTOCOL_ID;
    reply_head.extend_from_slice(&state.uuid);
    let payload = match kind {
        b'T' => state.xml.as_bytes().to_vec(),
        b'S' => state.status.clone(),
        b'B' => {
            if body.len() != 2 {
                return error("must be 2 parts message");
            }
            let names = String::from_utf8_lossy(&body[1]);
            let mut dump = serde_json::Map::new();
            for name in names.split(';') {
                if let Some((n, bb)) = state.blackboards.iter().find(|(n, _)| n == name) {
                    dump.insert(n.clone(), bb.clone());
                }
            }
            let mut out = Vec::new();
            msgpack::encode(&Value::Object(dump), &mut out);
            out
        }
        b'I' | b'R' | b'U' | b'D' | b'A' | b'X' | b'r' | b't' => {
            return error(&format!(
                "btc does not serve `{}` requests: hooks, breakpoints and recordings are not served (FULLTREE, STATUS and BLACKBOARD are)",
                request_name(kind)
            ))
        }
        _ => return error("Request not recognized"),
    };
    vec![reply_head, payload]
}

/// BT.CPP's name of a request type (`Monitor::ToString`).
fn request_name(kind: u8) -> &'static str {
    match kind {
        b'I' => "hook_insert",
        b'R' => "hook_remove",
        b'U' => "breakpoint_unlock",
        b'D' => "hooks_dump",
        b'A' => "hooks_remove_all",
        b'X' => "disable_hooks",
        b'r' => "toggle_recording",
        b't' => "get_transitions",
        _ => "undefined",
    }
}
