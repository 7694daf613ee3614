//! Just enough of ZeroMQ's wire protocol (ZMTP 3.0, RFC 23, NULL security) to be the two sockets
//! a Groot2 client talks to: a REP socket that answers each request on the connection it came
//! from, and a PUB socket that accepts subscribers and sends them nothing. libzmq peers (pyzmq,
//! cppzmq) speak to it as to any ZeroMQ socket of those types.
//!
//! Every connection has a thread of its own, so a slow or stuck client holds up only itself; a
//! peer that breaks the protocol, sends a frame past [`MAX_FRAME`] or does not finish its greeting
//! within [`GREETING_TIMEOUT`] is dropped.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// The largest frame a client may send: Groot2's requests are a 6-byte header and a short text.
pub const MAX_FRAME: u64 = 1 << 20;

/// The most frames one request may have (REQ's empty delimiter, the header, one payload).
pub const MAX_PARTS: usize = 16;

/// How long a peer has to send its greeting and its READY.
pub const GREETING_TIMEOUT: Duration = Duration::from_secs(5);

const MORE: u8 = 0x01;
const LONG: u8 = 0x02;
const COMMAND: u8 = 0x04;

/// A socket type, as the handshake's `Socket-Type` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SocketType {
    Rep,
    Pub,
}

impl SocketType {
    fn name(self) -> &'static [u8] {
        match self {
            SocketType::Rep => b"REP",
            SocketType::Pub => b"PUB",
        }
    }

    /// The peer types ZMTP lets talk to this one.
    fn accepts(self, peer: &[u8]) -> bool {
        match self {
            SocketType::Rep => peer == b"REQ" || peer == b"DEALER",
            SocketType::Pub => peer == b"SUB" || peer == b"XSUB",
        }
    }
}

fn bad(what: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, what.into())
}

/// The 64-byte greeting: signature, version 3.0, mechanism NULL, as-server 0, filler.
fn greeting() -> [u8; 64] {
    let mut g = [0u8; 64];
    g[0] = 0xFF;
    g[9] = 0x7F;
    g[10] = 3;
    g[11] = 0;
    g[12..16].copy_from_slice(b"NULL");
    g
}

/// One frame: its flags and its body.
struct Frame {
    flags: u8,
    body: Vec<u8>,
}

fn read_frame(s: &mut impl Read) -> io::Result<Frame> {
    let mut flags = [0u8; 1];
    s.read_exact(&mut flags)?;
    let flags = flags[0];
    if flags & !(MORE | LONG | COMMAND) != 0 {
        return Err(bad(format!("frame flags {flags:#04x}")));
    }
    let size = if flags & LONG != 0 {
        let mut b = [0u8; 8];
        s.read_exact(&mut b)?;
        u64::from_be_bytes(b)
    } else {
        let mut b = [0u8; 1];
        s.read_exact(&mut b)?;
        b[0] as u64
    };
    if size > MAX_FRAME {
        return Err(bad(format!("a frame of {size} bytes")));
    }
    let mut body = vec![0u8; size as usize];
    s.read_exact(&mut body)?;
    Ok(Frame { flags, body })
}

fn frame_bytes(out: &mut Vec<u8>, flags: u8, body: &[u8]) {
    if body.len() > 255 {
        out.push(flags | LONG);
        out.extend_from_slice(&(body.len() as u64).to_be_bytes());
    } else {
        out.push(flags);
        out.push(body.len() as u8);
    }
    out.extend_from_slice(body);
}

/// The READY command naming our socket type.
fn ready(ty: SocketType) -> Vec<u8> {
    let mut body = vec![5u8];
    body.extend_from_slice(b"READY");
    body.push(11);
    body.extend_from_slice(b"Socket-Type");
    body.extend_from_slice(&(ty.name().len() as u32).to_be_bytes());
    body.extend_from_slice(ty.name());
    let mut out = Vec::new();
    frame_bytes(&mut out, COMMAND, &body);
    out
}

/// The `Socket-Type` of a READY command's body, if it is one.
fn peer_type(body: &[u8]) -> io::Result<Vec<u8>> {
    let name_len = *body.first().ok_or_else(|| bad("an empty command"))? as usize;
    if body.get(1..1 + name_len) != Some(b"READY".as_slice()) {
        return Err(bad("the first command is not READY"));
    }
    let mut at = 1 + name_len;
    while at < body.len() {
        let n = body[at] as usize;
        let name = body
            .get(at + 1..at + 1 + n)
            .ok_or_else(|| bad("a cut property"))?;
        at += 1 + n;
        let len = body
            .get(at..at + 4)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(|| bad("a cut property"))?;
        at += 4;
        let value = body
            .get(at..at + len)
            .ok_or_else(|| bad("a cut property"))?;
        at += len;
        if name.eq_ignore_ascii_case(b"Socket-Type") {
            return Ok(value.to_vec());
        }
    }
    Err(bad("READY names no Socket-Type"))
}

/// A connection after its handshake.
pub struct Connection {
    stream: TcpStream,
}

impl Connection {
    /// Greets the peer as a socket of type `ty` and reads its greeting and READY.
    pub fn accept(mut stream: TcpStream, ty: SocketType) -> io::Result<Connection> {
        stream.set_nodelay(true)?;
        stream.set_read_timeout(Some(GREETING_TIMEOUT))?;
        stream.set_write_timeout(Some(GREETING_TIMEOUT))?;
        stream.write_all(&greeting())?;
        let mut theirs = [0u8; 64];
        stream.read_exact(&mut theirs)?;
        if theirs[0] != 0xFF || theirs[9] != 0x7F {
            return Err(bad("not a ZMTP greeting"));
        }
        if theirs[10] < 3 {
            return Err(bad(format!("ZMTP {} (3 or later is spoken)", theirs[10])));
        }
        if &theirs[12..16] != b"NULL" || theirs[16..32].iter().any(|&b| b != 0) {
            return Err(bad("a security mechanism other than NULL"));
        }
        stream.write_all(&ready(ty))?;
        let first = read_frame(&mut stream)?;
        if first.flags & COMMAND == 0 {
            return Err(bad("a message before READY"));
        }
        let peer = peer_type(&first.body)?;
        if !ty.accepts(&peer) {
            return Err(bad(format!(
                "a {} socket cannot talk to a {} socket",
                String::from_utf8_lossy(ty.name()),
                String::from_utf8_lossy(&peer)
            )));
        }
        stream.set_read_timeout(None)?;
        Ok(Connection { stream })
    }

    /// The next message (its frames, the REQ envelope included), answering PING commands and
    /// passing over other commands on the way.
    pub fn receive(&mut self) -> io::Result<Vec<Vec<u8>>> {
        let mut parts = Vec::new();
        loop {
            let f = read_frame(&mut self.stream)?;
            if f.flags & COMMAND != 0 {
                if f.body.get(1..5) == Some(b"PING".as_slice()) && f.body[0] == 4 {
                    let mut pong = vec![4u8];
                    pong.extend_from_slice(b"PONG");
                    // The context the PING asked to be echoed, after its 2-byte TTL.
                    pong.extend_from_slice(f.body.get(7..).unwrap_or(&[]));
                    let mut out = Vec::new();
                    frame_bytes(&mut out, COMMAND, &pong);
                    self.stream.write_all(&out)?;
                }
                continue;
            }
            if parts.len() == MAX_PARTS {
                return Err(bad(format!("a message of more than {MAX_PARTS} frames")));
            }
            parts.push(f.body);
            if f.flags & MORE == 0 {
                return Ok(parts);
            }
        }
    }

    /// Sends one message of `parts` frames.
    pub fn send(&mut self, parts: &[Vec<u8>]) -> io::Result<()> {
        let mut out = Vec::new();
        for (i, p) in parts.iter().enumerate() {
            let more = if i + 1 < parts.len() { MORE } else { 0 };
            frame_bytes(&mut out, more, p);
        }
        self.stream.write_all(&out)
    }

    /// Drops the connection whatever its thread is doing.
    pub fn shutdown(&self) {
        let _ = self.stream.shutdown(std::net::Shutdown::Both);
    }

    pub fn try_clone(&self) -> io::Result<Connection> {
        Ok(Connection {
            stream: self.stream.try_clone()?,
        })
    }
}

/// A REQ peer's request split from its envelope: the frames up to and including the first empty
/// one (sent back with the reply), and the request's own frames.
pub fn split_envelope(mut parts: Vec<Vec<u8>>) -> (Vec<Vec<u8>>, Vec<Vec<u8>>) {
    match parts.iter().position(Vec::is_empty) {
        Some(i) => {
            let body = parts.split_off(i + 1);
            (parts, body)
        }
        None => (Vec::new(), parts),
    }
}
