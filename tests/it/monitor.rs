//! The Groot2 server's replies and its robustness, from a ZeroMQ peer written here (the real
//! clients, btview's and BT.CPP's, are in scripts/groot2_check.py).

use btc::monitor::{answer, Groot2, State};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

fn state() -> State {
    State {
        uuid: [7; 16],
        xml: "<root/>".into(),
        status: vec![1, 0, 1],
        blackboards: vec![(String::new(), serde_json::json!({"tick": 3}))],
    }
}

#[test]
fn test_replies_are_groot2_publisher_s() {
    let s = state();
    let head = vec![2, b'T', 1, 2, 3, 4];
    let r = answer(std::slice::from_ref(&head), &s);
    assert_eq!(r[0][..6], head[..]);
    assert_eq!(r[0][6..], [7; 16]);
    assert_eq!(r[1], b"<root/>");
    let r = answer(&[vec![2, b'S', 9, 9, 9, 9]], &s);
    assert_eq!(r[1], vec![1, 0, 1]);
    // A BLACKBOARD request needs the names' frame; an unknown name gives an empty map.
    assert_eq!(
        answer(&[vec![2, b'B', 0, 0, 0, 0]], &s)[1],
        b"must be 2 parts message"
    );
    let r = answer(&[vec![2, b'B', 0, 0, 0, 0], b"nope".to_vec()], &s);
    assert_eq!(r[1], vec![0x80]);
    let r = answer(&[vec![2, b'B', 0, 0, 0, 0], b";".to_vec()], &s);
    assert_eq!(r[1], [0x81, 0xa0, 0x81, 0xa4, b't', b'i', b'c', b'k', 3]);
    // What is not served says so; BT.CPP's own messages otherwise.
    let r = answer(&[vec![2, b'I', 0, 0, 0, 0], b"{}".to_vec()], &s);
    assert_eq!(r[0], b"error");
    assert!(String::from_utf8_lossy(&r[1]).contains("not served"));
    assert_eq!(
        answer(&[vec![2, b'?', 0, 0, 0, 0]], &s)[1],
        b"Request not recognized"
    );
    assert_eq!(answer(&[b"xy".to_vec()], &s)[1], b"wrong request header");
    assert_eq!(answer(&[], &s)[1], b"wrong request header");
}

/// A REQ peer: greeting, READY, then requests.
fn req(port: u16) -> TcpStream {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut g = [0u8; 64];
    g[0] = 0xFF;
    g[9] = 0x7F;
    g[10] = 3;
    g[12..16].copy_from_slice(b"NULL");
    s.write_all(&g).unwrap();
    let mut theirs = [0u8; 64];
    s.read_exact(&mut theirs).unwrap();
    assert_eq!((theirs[0], theirs[9], theirs[10]), (0xFF, 0x7F, 3));
    let mut ready = vec![0x04, 25, 5];
    ready.extend_from_slice(b"READY\x0bSocket-Type\x00\x00\x00\x03REQ");
    s.write_all(&ready).unwrap();
    // Their READY: flags, size, body.
    let mut fs = [0u8; 2];
    s.read_exact(&mut fs).unwrap();
    assert_eq!(fs[0], 0x04);
    let mut body = vec![0u8; fs[1] as usize];
    s.read_exact(&mut body).unwrap();
    assert!(body.windows(3).any(|w| w == b"REP"));
    s
}

/// Sends an empty delimiter and `head`, reads the reply's frames.
fn ask(s: &mut TcpStream, head: &[u8]) -> Vec<Vec<u8>> {
    let mut out = vec![0x01, 0x00, 0x00, head.len() as u8];
    out.extend_from_slice(head);
    s.write_all(&out).unwrap();
    let mut parts = Vec::new();
    loop {
        let mut f = [0u8; 1];
        s.read_exact(&mut f).unwrap();
        let len = if f[0] & 0x02 != 0 {
            let mut b = [0u8; 8];
            s.read_exact(&mut b).unwrap();
            u64::from_be_bytes(b) as usize
        } else {
            let mut b = [0u8; 1];
            s.read_exact(&mut b).unwrap();
            b[0] as usize
        };
        let mut body = vec![0u8; len];
        s.read_exact(&mut body).unwrap();
        parts.push(body);
        if f[0] & 0x01 == 0 {
            return parts;
        }
    }
}

#[test]
fn test_garbage_and_dropped_peers_leave_the_server_answering() {
    let port = 26667;
    let server = Groot2::serve(port).unwrap();
    server.publish(|s| *s = state());
    // Garbage, a cut greeting, a frame of 2^40 bytes announced, a wrong peer type.
    let mut g = TcpStream::connect(("127.0.0.1", port)).unwrap();
    g.write_all(&[0x42; 100]).unwrap();
    let mut cut = TcpStream::connect(("127.0.0.1", port)).unwrap();
    cut.write_all(&[0xFF, 0, 0]).unwrap();
    let mut big = req(port);
    big.write_all(&[0x02]).unwrap();
    big.write_all(&(1u64 << 40).to_be_bytes()).unwrap();
    let mut probe = [0u8; 1];
    // The server drops it rather than waiting for a terabyte.
    assert_eq!(big.read(&mut probe).unwrap_or(0), 0);
    let mut s = req(port);
    let r = ask(&mut s, &[2, b'T', 1, 2, 3, 4]);
    assert_eq!(r[0], b"");
    assert_eq!(r[2], b"<root/>");
    assert!(server.watched());
    assert!(server.answered() >= 1);
    drop(s);
    drop(server);
    // Closed: both ports free again.
    let again = Groot2::serve(port).unwrap();
    drop(again);
}

/// A request that comes before the tree is known is answered with the tree once it is, never
/// with an empty one (CI once asked while a run still loaded its policies); a server closed
/// while a request waits drops the connection.
#[test]
fn test_a_request_before_the_tree_waits_for_it() {
    let port = 26677;
    let server = Groot2::serve(port).unwrap();
    let mut s = req(port);
    let asked = std::thread::spawn(move || ask(&mut s, &[2, b'T', 1, 2, 3, 4]));
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        !asked.is_finished(),
        "answered before any tree was published"
    );
    assert_eq!(server.answered(), 0);
    server.publish(|s| *s = state());
    let r = asked.join().unwrap();
    assert_eq!(r[2], b"<root/>");
    assert_eq!(r[1][6..], [7; 16]);
    drop(server);

    let server = Groot2::serve(port).unwrap();
    let mut s = req(port);
    let mut out = vec![0x01, 0x00, 0x00, 6];
    out.extend_from_slice(&[2, b'T', 1, 2, 3, 4]);
    s.write_all(&out).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    drop(server);
    let mut probe = [0u8; 1];
    assert_eq!(s.read(&mut probe).unwrap_or(0), 0);
}

/// Ctrl-C ends a paced `--groot2` run at once (before, a run at 1 tick a second would have gone
/// on until its episode's 4,096th tick), and a `--pause`d one that no client ever asked.
#[cfg(unix)]
#[test]
fn test_a_signal_ends_a_paced_or_waiting_run() {
    for (port, pace) in [
        ("--groot2=26767", "--tick-rate=1"),
        ("--groot2=26769", "--pause"),
    ] {
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
            .args([
                "run",
                "--scenario",
                "2",
                "--episodes",
                "3",
                "--config",
                "scripted",
            ])
            .args([port, pace])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        crate::interrupt_and_wait(child, "-INT", 5);
    }
}

/// A port already taken is an error that names it and the way out, before any episode runs.
#[test]
fn test_a_taken_port_is_named() {
    let _taken = std::net::TcpListener::bind(("0.0.0.0", 26871)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
        .args([
            "run",
            "--scenario",
            "1",
            "--episodes",
            "1",
            "--config",
            "scripted",
        ])
        .args(["--groot2=26870", "--tick-rate=0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("port 26871") && err.contains("give another port"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let top = std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
        .args([
            "run",
            "--scenario",
            "1",
            "--episodes",
            "1",
            "--groot2=65535",
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&top.stderr).contains("give a lower one"));
}
