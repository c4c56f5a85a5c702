//! Unit tests on pickles written by CPython 3.11 / numpy 2.4 (`pickle.dumps(obj, protocol=P)`).

use super::*;

fn s(x: &str) -> Value {
    Value::Str(x.into())
}

#[test]
fn protocol_0_and_1_text_opcodes() {
    // pickle.dumps({'a': [1, 2.5, 'x', None, True, (3, -70000000000)], 'b': b'\x00\xff'}, 0)
    let p0 = b"(dp0\nVa\np1\n(lp2\nI1\naF2.5\naVx\np3\naNaI01\na(I3\nL-70000000000L\ntp4\nasVb\np5\nc_codecs\nencode\np6\n(V\\u0000\xff\np7\nVlatin1\np8\ntp9\nRp10\ns.";
    let list = Value::List(vec![
        Value::Int(1),
        Value::Float(2.5),
        s("x"),
        Value::None,
        Value::Bool(true),
        Value::Tuple(vec![Value::Int(3), Value::Int(-70_000_000_000)]),
    ]);
    let v = unpickle(p0).unwrap();
    assert_eq!(v.get("a"), Some(&list));
    assert_eq!(v.get("b"), Some(&Value::Bytes(vec![0, 255])));
    // Protocol 1 of the same list.
    let p1 = b"}q\x00X\x01\x00\x00\x00aq\x01]q\x02(K\x01G@\x04\x00\x00\x00\x00\x00\x00X\x01\x00\x00\x00xq\x03NI01\n(K\x03L-70000000000L\ntq\x04es.";
    assert_eq!(unpickle(p1).unwrap().get("a"), Some(&list));
}

#[test]
fn long1_integers_and_shared_memo_entries() {
    // [2**62, -2**63, 12345678901234567890 % 2**63]
    let b = b"\x80\x02]q\x00(\x8a\x08\x00\x00\x00\x00\x00\x00\x00@\x8a\x08\x00\x00\x00\x00\x00\x00\x00\x80\x8a\x08\xd2\n\x1f\xeb\x8c\xa9T+e.";
    assert_eq!(
        unpickle(b).unwrap(),
        Value::List(vec![
            Value::Int(1 << 62),
            Value::Int(i64::MIN),
            Value::Int((12_345_678_901_234_567_890u64 % (1 << 63)) as i64)
        ])
    );
    // 2**64 does not fit.
    let big = b"\x80\x02\x8a\x09\x00\x00\x00\x00\x00\x00\x00\x00\x01.";
    assert!(matches!(unpickle(big), Err(PickleError::Invalid { .. })));
    // frozenset([1]), protocol 4 with FRAME and MEMOIZE.
    let f = b"\x80\x04\x95\x06\x00\x00\x00\x00\x00\x00\x00(K\x01\x91\x94.";
    assert_eq!(unpickle(f).unwrap(), Value::Set(vec![Value::Int(1)]));
}

#[test]
fn big_endian_fortran_array_is_converted() {
    // np.asfortranarray(np.arange(6, dtype='>i4').reshape(2, 3)), protocol 2 (Python 3).
    let b = b"\x80\x02cnumpy._core.multiarray\n_reconstruct\nq\x00cnumpy\nndarray\nq\x01K\x00\x85q\x02c_codecs\nencode\nq\x03X\x01\x00\x00\x00bq\x04X\x06\x00\x00\x00latin1q\x05\x86q\x06Rq\x07\x87q\x08Rq\t(K\x01K\x02K\x03\x86q\ncnumpy\ndtype\nq\x0bX\x02\x00\x00\x00i4q\x0c\x89\x88\x87q\rRq\x0e(K\x03X\x01\x00\x00\x00>q\x0fNNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tq\x10b\x88h\x03X\x18\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x03\x00\x00\x00\x01\x00\x00\x00\x04\x00\x00\x00\x02\x00\x00\x00\x05q\x11h\x05\x86q\x12Rq\x13tq\x14b.";
    match unpickle(b).unwrap() {
        Value::Array(a) => {
            assert_eq!(a.dtype, crate::dtype::DType::I32);
            assert_eq!(a.shape, vec![2, 3]);
            assert_eq!(a.to_i64_vec().unwrap(), vec![0, 1, 2, 3, 4, 5]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn protocol_5_frombuffer_fortran_array() {
    // np.asfortranarray(np.arange(6, dtype='<f4').reshape(2, 3)), protocol 5 (BYTEARRAY8).
    let b = b"\x80\x05\x95\x8e\x00\x00\x00\x00\x00\x00\x00\x8c\x13numpy._core.numeric\x94\x8c\x0b_frombuffer\x94\x93\x94(\x96\x18\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00@@\x00\x00\x80?\x00\x00\x80@\x00\x00\x00@\x00\x00\xa0@\x94\x8c\x05numpy\x94\x8c\x05dtype\x94\x93\x94\x8c\x02f4\x94\x89\x88\x87\x94R\x94(K\x03\x8c\x01<\x94NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00t\x94bK\x02K\x03\x86\x94\x8c\x01F\x94t\x94R\x94.";
    match unpickle(b).unwrap() {
        Value::Array(a) => {
            assert_eq!(a.shape, vec![2, 3]);
            assert_eq!(a.to_f64_vec(), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn forbidden_globals_are_named_and_nothing_runs() {
    for (m, n) in [
        ("os", "system"),
        ("builtins", "eval"),
        ("subprocess", "Popen"),
    ] {
        let b = format!("\u{80}\u{2}c{m}\n{n}\nX\u{1}\0\0\0x\u{85}R.");
        let bytes: Vec<u8> = b.chars().map(|c| c as u8).collect();
        match unpickle(&bytes) {
            Err(PickleError::ForbiddenGlobal {
                module,
                name,
                offset,
            }) => {
                assert_eq!((module.as_str(), name.as_str(), offset), (m, n, 2));
            }
            other => panic!("{other:?}"),
        }
    }
    // An allowed global cannot be abused as a generic caller: numpy.dtype of an object type.
    let b = b"\x80\x02cnumpy\ndtype\nX\x02\x00\x00\x00O8\x85R.";
    assert!(matches!(unpickle(b), Err(PickleError::BadObject { .. })));
    // _reconstruct of something other than ndarray.
    let b =
        b"\x80\x02cnumpy.core.multiarray\n_reconstruct\nc__builtin__\nset\nK\x00\x85U\x01b\x87R.";
    assert!(matches!(unpickle(b), Err(PickleError::Invalid { .. })));
}

#[test]
fn declared_lengths_are_checked_before_allocating() {
    let b = b"\x80\x04\x8e\xff\xff\xff\xff\xff\xff\xff\xff.";
    match unpickle(b) {
        Err(PickleError::DeclaredLength {
            declared,
            remaining,
            ..
        }) => {
            assert_eq!((declared, remaining), (u64::MAX, 1));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(unpickle(b""), Err(PickleError::Truncated { .. })));
    assert!(matches!(
        unpickle(b"\x80\x06N."),
        Err(PickleError::Unsupported { .. })
    ));
}

#[test]
fn deep_tuples_and_repeated_copies_are_bounded() {
    // 100000 nested 1-tuples: refused at creation (and dropping never recurses deeply).
    let mut b = b"\x80\x02K\x01".to_vec();
    b.extend(std::iter::repeat_n(0x85u8, 100_000));
    b.push(b'.');
    match unpickle(&b) {
        Err(PickleError::Limit { what, .. }) => assert_eq!(what, "nesting depth"),
        other => panic!("{other:?}"),
    }
    // A 2000-item list copied into a new set 5000 times: the copies are bounded by the input.
    let mut b = b"\x80\x02c__builtin__\nset\nq\x00](".to_vec();
    b.extend(std::iter::repeat_n(b"K\x01".as_slice(), 2000).flatten());
    b.extend_from_slice(b"eq\x01");
    for _ in 0..5000 {
        b.extend_from_slice(b"h\x00h\x01\x85R0");
    }
    b.push(b'.');
    match unpickle(&b) {
        Err(PickleError::Limit { what, .. }) => {
            assert_eq!(what, "values copied between containers")
        }
        other => panic!("{other:?}"),
    }
}
