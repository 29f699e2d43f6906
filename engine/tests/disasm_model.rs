//! Disassembly (listing, infix expression) and model files (atomic save, checked load).

mod common;

use evojit_engine::disasm::{self, MAX_EXPRESSION_NODES};
use evojit_engine::isa::{self, Instr, Op, Operand};
use evojit_engine::{MachineSpec, Model, Program};

fn w(op: Op, dst: u8, src1: u8, src2: Operand) -> u32 {
    isa::encode(&Instr { op, dst, src1, src2 })
}

fn float() -> MachineSpec {
    let mut m = MachineSpec::float(
        vec!["x".into(), "y".into()],
        vec!["out".into()],
        vec![0.0, 1.0, 2.0, -1.5, 0.5],
    );
    m.ops.extend([Op::Sin, Op::Log, Op::Sqrt, Op::Abs, Op::Exp]);
    m
}

#[test]
fn listing_in_the_papers_form() {
    let m = common::khepera_machine();
    let s = |k: u8| m.first_input() as u8 + k;
    let (a, c, d, motor1) = (0, 2, 3, m.first_output() as u8);
    let p = Program::load(
        vec![
            w(Op::Add, a, s(3), Operand::Imm(4)),
            w(Op::Shr, d, s(2), Operand::Reg(s(1))),
            w(Op::Or, c, a, Operand::Imm(8)),
            w(Op::Mul, motor1, c, Operand::Imm(9)),
        ],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::listing(&p, &m, false), "a=s3 + 4;\nd=s2 >> s1;\nc=a | 8;\nmotor1=c * 9;\n");
    assert_eq!(disasm::listing(&p, &m, true), "a=s3 + 4;\nc=a | 8;\nmotor1=c * 9;\n");
}

#[test]
fn float_listing_prints_constants_and_unary_ops() {
    let m = float();
    let (x, out) = (m.first_input() as u8, m.first_output() as u8);
    let p = Program::load(
        vec![w(Op::Sin, 0, x, Operand::Reg(0)), w(Op::Mul, out, 0, Operand::Imm(3))],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::listing(&p, &m, true), "a=sin(x);\nout=a * (-1.5);\n");
}

#[test]
fn expression_substitutes_and_simplifies() {
    let m = float();
    let (x, y, out) = (m.first_input() as u8, m.first_input() as u8 + 1, m.first_output() as u8);
    // a = x*x; b = a + 0; out = b + x; plus an intron.
    let p = Program::load(
        vec![
            w(Op::Mul, 0, x, Operand::Reg(x)),
            w(Op::Add, 1, 0, Operand::Imm(0)),
            w(Op::Mul, 2, y, Operand::Reg(y)),
            w(Op::Add, out, 1, Operand::Reg(x)),
        ],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::expression(&p, &m, 0, None), "x * x + x");
    assert_eq!(disasm::expression(&p, &m, 0, Some((0.5, 2.0))), "0.5 + 2*(x * x + x)");
    assert_eq!(disasm::expression(&p, &m, 0, Some((-1.0, -3.0))), "-1 + (-3)*(x * x + x)");

    // out = x - (y - x) needs parentheses; c*1, x-x, double negation fold away.
    let p = Program::load(
        vec![
            w(Op::Sub, 0, y, Operand::Reg(x)),
            w(Op::Mul, 0, 0, Operand::Imm(1)),
            w(Op::Sub, 1, x, Operand::Reg(x)),
            w(Op::Sub, 0, 0, Operand::Reg(1)),
            w(Op::Sub, out, x, Operand::Reg(0)),
        ],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::expression(&p, &m, 0, None), "x - (y - x)");

    // Protected functions are written out; constants fold with machine arithmetic.
    let p = Program::load(
        vec![
            w(Op::Log, 0, x, Operand::Reg(0)),
            w(Op::Add, 1, 0, Operand::Reg(0)),
            w(Op::Sqrt, 2, y, Operand::Reg(0)),
            w(Op::Div, 1, 1, Operand::Reg(2)),
            w(Op::Add, 3, 4, Operand::Imm(2)), // e = 0 + 2
            w(Op::Mul, 3, 3, Operand::Imm(4)), // e = 2 * 0.5 = 1
            w(Op::Mul, out, 1, Operand::Reg(3)),
        ],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::expression(&p, &m, 0, None), "(log(Abs(x)) + log(Abs(x))) / sqrt(Abs(y))");

    // x*0 is not folded when x may be infinite (exp overflows).
    let p = Program::load(
        vec![w(Op::Exp, 0, x, Operand::Reg(0)), w(Op::Mul, out, 0, Operand::Imm(0))],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::expression(&p, &m, 0, None), "exp(x) * 0");
    let p = Program::load(
        vec![w(Op::Sin, 0, x, Operand::Reg(0)), w(Op::Mul, out, 0, Operand::Imm(0))],
        &m,
    )
    .unwrap();
    assert_eq!(disasm::expression(&p, &m, 0, None), "0");
}

#[test]
fn shared_subterms_do_not_explode() {
    let m = float();
    let (x, out) = (m.first_input() as u8, m.first_output() as u8);
    // a = x; then a = a*a + ... 40 times doubles the expanded size each time.
    let mut code = vec![w(Op::Add, 0, x, Operand::Imm(1))];
    for _ in 0..40 {
        code.push(w(Op::Mul, 0, 0, Operand::Reg(0)));
    }
    code.push(w(Op::Add, out, 0, Operand::Reg(x)));
    let p = Program::load(code, &m).unwrap();
    assert!(disasm::try_expression(&p, &m, 0, None).is_none());
    let s = disasm::expression(&p, &m, 0, None);
    assert!(s.starts_with(&format!("# expression exceeds {MAX_EXPRESSION_NODES} nodes")), "{s}");
    assert!(s.lines().count() > 40);
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("evojit-model-test-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn model_round_trip_and_predict() {
    let m = float();
    let (x, out) = (m.first_input() as u8, m.first_output() as u8);
    let p = Program::load(
        vec![w(Op::Mul, 0, x, Operand::Reg(x)), w(Op::Add, out, 0, Operand::Reg(x))],
        &m,
    )
    .unwrap();
    let model = Model::new(
        m.clone(),
        &p,
        Some((1.0, 2.0)),
        serde_json::json!({"problem": "koza-1", "seed": 3}),
    );
    assert_eq!(model.expression.as_deref(), Some("1 + 2*(x * x + x)"));
    let dir = tmpdir("rt");
    let path = dir.join("model.json");
    model.save(&path).unwrap();
    let back = Model::load(&path).unwrap();
    assert_eq!(back, model);
    let pred = back.predict_f64(&[vec![1.0, 2.0], vec![0.0, 0.0]]).unwrap();
    assert_eq!(pred, vec![5.0, 13.0]);
    assert!(back.predict_f64(&[vec![1.0]]).is_err());
    // Only the model itself is left in the directory (no temp files).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_load_errors_name_file_and_field() {
    let m = common::khepera_machine();
    let p = Program::load(vec![w(Op::Add, 0, 0, Operand::Imm(1)); 20], &m).unwrap();
    let model = Model::new(m, &p, None, serde_json::Value::Null);
    let dir = tmpdir("err");
    let path = dir.join("model.json");
    let check = |text: &str, want: &str| {
        std::fs::write(&path, text).unwrap();
        let e = Model::load(&path).unwrap_err().to_string();
        assert!(e.contains("model.json") && e.contains(want), "{e:?} lacks {want:?}");
        assert!(!e.contains('\n'), "one line: {e:?}");
    };
    let good = serde_json::to_value(&model).unwrap();
    check("{\n  \"format\": ", "model.json:2:");
    let mut v = good.clone();
    v["format"] = "something-else".into();
    check(&v.to_string(), "format is \"something-else\"");
    let mut v = good.clone();
    v["version"] = 2.into();
    check(&v.to_string(), "version 2");
    let mut v = good.clone();
    v["machine"]["calc_registers"] = 0.into();
    check(&v.to_string(), "machine.calc_registers = 0");
    let mut v = good.clone();
    v["code"][17] = 0x1234u32.into();
    check(&v.to_string(), "code[17] (0x00001234): bits 31..30");
    let mut v = good.clone();
    v["extra"] = 1.into();
    check(&v.to_string(), "unknown field `extra`");
    assert!(
        Model::load(&dir.join("missing.json")).unwrap_err().to_string().contains("missing.json")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
