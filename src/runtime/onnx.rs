//! A policy's networks as ONNX models (`btc export-policy`), written without an ONNX library: the
//! protobuf wire format of the few messages a model needs, by hand. The graph is the MLP as
//! [`super::policy::Mlp::forward`] computes it: per layer a `Gemm` (`x · Wᵀ + b`, the weights stored
//! row-major `[out][in]` as in the `.btp`, so `transB = 1`) and a `Tanh` between layers. Opset 17
//! (Gemm and Tanh have not changed since opset 13), IR version 8.

use super::policy::Mlp;

/// The opset the graphs use.
pub const OPSET: i64 = 17;
const IR_VERSION: i64 = 8;
/// TensorProto.DataType FLOAT.
const FLOAT: i64 = 1;

/// Protobuf encoding: varints and length-delimited fields, enough for ONNX's messages.
#[derive(Default)]
struct Message(Vec<u8>);

impl Message {
    fn varint(&mut self, mut v: u64) {
        loop {
            let byte = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.0.push(byte);
                return;
            }
            self.0.push(byte | 0x80);
        }
    }
    fn key(&mut self, field: u32, wire: u8) {
        self.varint(((field as u64) << 3) | wire as u64);
    }
    fn int(&mut self, field: u32, v: i64) -> &mut Self {
        self.key(field, 0);
        self.varint(v as u64);
        self
    }
    fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }
    fn string(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }
    fn message(&mut self, field: u32, m: &Message) -> &mut Self {
        self.bytes(field, &m.0)
    }
}

/// ValueInfoProto of a float tensor `[N, width]`, N free (`dim_param`).
fn value_info(name: &str, width: usize) -> Message {
    let mut batch = Message::default();
    batch.string(2, "N");
    let mut cols = Message::default();
    cols.int(1, width as i64);
    let mut shape = Message::default();
    shape.message(1, &batch).message(1, &cols);
    let mut tensor = Message::default();
    tensor.int(1, FLOAT).message(2, &shape);
    let mut ty = Message::default();
    ty.message(1, &tensor);
    let mut v = Message::default();
    v.string(1, name).message(2, &ty);
    v
}

/// TensorProto: an initializer of float32 values, little-endian raw data.
fn initializer(name: &str, dims: &[usize], values: &[f32]) -> Message {
    let mut t = Message::default();
    for &d in dims {
        t.int(1, d as i64);
    }
    t.int(2, FLOAT).string(8, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    t.bytes(9, &raw);
    t
}

fn node(op: &str, name: &str, inputs: &[&str], output: &str, attrs: &[Message]) -> Message {
    let mut n = Message::default();
    for i in inputs {
        n.string(1, i);
    }
    n.string(2, output).string(3, name).string(4, op);
    for a in attrs {
        n.message(5, a);
    }
    n
}

/// AttributeProto of type INT.
fn int_attr(name: &str, v: i64) -> Message {
    let mut a = Message::default();
    // name (1), i (3), type (20) = INT (2)
    a.string(1, name).int(3, v).int(20, 2);
    a
}

/// What a policy's models say of it in their `metadata_props`: its action and configuration, the
/// fingerprint of the spec it was trained for, the world's version, its seed and steps.
pub fn policy_metadata(m: &super::policy::PolicyMeta) -> Vec<(String, String)> {
    vec![
        ("btc.action".into(), m.action.clone()),
        ("btc.config".into(), m.config.clone()),
        ("btc.fingerprint".into(), m.fingerprint.clone()),
        ("btc.world_version".into(), m.world_version.clone()),
        ("btc.seed".into(), m.seed.to_string()),
        ("btc.timesteps".into(), m.timesteps.to_string()),
    ]
}

/// The ONNX model of `mlp`: input `input` `[N, sizes[0]]` float32, output `output` `[N, last]`,
/// with `metadata` as the model's `metadata_props`, in order.
pub fn model(
    mlp: &Mlp,
    graph_name: &str,
    input: &str,
    output: &str,
    doc: &str,
    metadata: &[(String, String)],
) -> Vec<u8> {
    let mut g = Message::default();
    let mut current = input.to_string();
    let last = mlp.layers.len() - 1;
    for (i, (w, b)) in mlp.layers.iter().enumerate() {
        let (n_in, n_out) = (mlp.sizes[i], mlp.sizes[i + 1]);
        let (wn, bn) = (format!("layer{i}.weight"), format!("layer{i}.bias"));
        g.message(5, &initializer(&wn, &[n_out, n_in], w));
        g.message(5, &initializer(&bn, &[n_out], b));
        let linear = if i == last {
            output.to_string()
        } else {
            format!("layer{i}.linear")
        };
        g.message(
            1,
            &node(
                "Gemm",
                &format!("layer{i}.gemm"),
                &[&current, &wn, &bn],
                &linear,
                &[int_attr("transB", 1)],
            ),
        );
        current = linear;
        if i < last {
            let act = format!("layer{i}.tanh");
            g.message(1, &node("Tanh", &act, &[&current], &act, &[]));
            current = act;
        }
    }
    g.string(2, graph_name);
    g.message(11, &value_info(input, mlp.sizes[0]));
    g.message(12, &value_info(output, *mlp.sizes.last().expect("layers")));
    let mut opset = Message::default();
    opset.string(1, "").int(2, OPSET);
    let mut m = Message::default();
    m.int(1, IR_VERSION)
        .string(2, "btc")
        .string(3, env!("CARGO_PKG_VERSION"))
        .string(6, doc)
        .message(7, &g)
        .message(8, &opset);
    for (key, value) in metadata {
        // StringStringEntryProto: key (1), value (2).
        let mut entry = Message::default();
        entry.string(1, key).string(2, value);
        m.message(14, &entry);
    }
    m.0
}
