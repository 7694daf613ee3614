//! JSON values as MessagePack, the encoding of BT.CPP's blackboard replies
//! (`nlohmann::json::to_msgpack`): the smallest form of each integer, floats as float64.

use serde_json::Value;

pub fn encode(v: &Value, out: &mut Vec<u8>) {
    match v {
        Value::Null => out.push(0xc0),
        Value::Bool(b) => out.push(if *b { 0xc3 } else { 0xc2 }),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                unsigned(u, out)
            } else if let Some(i) = n.as_i64() {
                signed(i, out)
            } else {
                out.push(0xcb);
                out.extend_from_slice(&n.as_f64().unwrap_or(f64::NAN).to_be_bytes());
            }
        }
        Value::String(s) => {
            let n = s.len();
            if n < 32 {
                out.push(0xa0 | n as u8);
            } else if n <= u8::MAX as usize {
                out.extend_from_slice(&[0xd9, n as u8]);
            } else if n <= u16::MAX as usize {
                out.push(0xda);
                out.extend_from_slice(&(n as u16).to_be_bytes());
            } else {
                out.push(0xdb);
                out.extend_from_slice(&(n as u32).to_be_bytes());
            }
            out.extend_from_slice(s.as_bytes());
        }
        Value::Array(a) => {
            length(a.len(), 0x90, 0xdc, out);
            a.iter().for_each(|x| encode(x, out));
        }
        Value::Object(m) => {
            length(m.len(), 0x80, 0xde, out);
            for (k, x) in m {
                encode(&Value::String(k.clone()), out);
                encode(x, out);
            }
        }
    }
}

/// An array's or a map's length: a fix form below 16, else 16 or 32 bits after `long`.
fn length(n: usize, fix: u8, long: u8, out: &mut Vec<u8>) {
    if n < 16 {
        out.push(fix | n as u8);
    } else if n <= u16::MAX as usize {
        out.push(long);
        out.extend_from_slice(&(n as u16).to_be_bytes());
    } else {
        out.push(long + 1);
        out.extend_from_slice(&(n as u32).to_be_bytes());
    }
}

fn unsigned(u: u64, out: &mut Vec<u8>) {
    if u < 128 {
        out.push(u as u8);
    } else if u <= u8::MAX as u64 {
        out.extend_from_slice(&[0xcc, u as u8]);
    } else if u <= u16::MAX as u64 {
        out.push(0xcd);
        out.extend_from_slice(&(u as u16).to_be_bytes());
    } else if u <= u32::MAX as u64 {
        out.push(0xce);
        out.extend_from_slice(&(u as u32).to_be_bytes());
    } else {
        out.push(0xcf);
        out.extend_from_slice(&u.to_be_bytes());
    }
}

fn signed(i: i64, out: &mut Vec<u8>) {
    if i >= -32 {
        out.push(i as i8 as u8);
    } else if i >= i8::MIN as i64 {
        out.extend_from_slice(&[0xd0, i as i8 as u8]);
    } else if i >= i16::MIN as i64 {
        out.push(0xd1);
        out.extend_from_slice(&(i as i16).to_be_bytes());
    } else if i >= i32::MIN as i64 {
        out.push(0xd2);
        out.extend_from_slice(&(i as i32).to_be_bytes());
    } else {
        out.push(0xd3);
        out.extend_from_slice(&i.to_be_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::encode;
    use serde_json::json;

    #[test]
    fn encodes_as_msgpack_specifies() {
        let mut out = Vec::new();
        encode(
            &json!({"a": [1, -1, 300, true, null, 0.5], "b": "x"}),
            &mut out,
        );
        assert_eq!(
            out,
            [
                0x82, 0xa1, b'a', 0x96, 0x01, 0xff, 0xcd, 0x01, 0x2c, 0xc3, 0xc0, 0xcb, 0x3f, 0xe0,
                0, 0, 0, 0, 0, 0, 0xa1, b'b', 0xa1, b'x'
            ]
        );
    }
}
