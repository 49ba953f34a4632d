//! The trajectory file reader: columns by header name (a pandas index column ignored), units
//! from the header, and the ambiguous or broken files it refuses, naming what it found.

use servohex::signals::{parse_trajectory_csv, read_trajectory_csv, Column, CsvOptions};
use servohex::Error;
use std::f64::consts::PI;

// t = 0, 0.01, ..., 5 s and a pose that differs per DOF (m, rad)
fn row(k: usize) -> [f64; 7] {
    let t = k as f64 * 0.01;
    [t, 0.01 * t.sin(), 0.02 * t.cos(), 0.5 + 0.003 * t, 0.01 * t, -0.02 * t, 0.001 * k as f64]
}

// what pandas `DataFrame(...).to_csv(path)` writes: an index column with an empty name first
fn pandas_text(rows: usize) -> String {
    let mut text = String::from(",t,x,y,z,phi,theta,psi\n");
    for k in 0..rows {
        let r = row(k);
        text += &format!("{k},{}\n", r.map(|v| format!("{v}")).join(","));
    }
    text
}

fn parse(text: &str) -> servohex::Result<servohex::signals::TrajectorySamples> {
    parse_trajectory_csv(text, "traj.csv", &CsvOptions::default())
}

fn message(text: &str) -> String {
    match parse(text) {
        Err(e @ Error::File { .. }) => e.to_string(),
        other => panic!("expected a file error, got {other:?}"),
    }
}

#[test]
fn pandas_file_with_an_index_column_is_read_by_name() {
    let s = parse(&pandas_text(501)).unwrap();
    assert_eq!(s.times.len(), 501);
    // 5 s, not the 500 s of the index column read as the time
    assert!((s.times[500] - 5.0).abs() < 1e-12, "{}", s.times[500]);
    for k in [0, 17, 500] {
        let r = row(k);
        for i in 0..6 {
            assert!((s.poses[k][i] - r[i + 1]).abs() < 1e-15, "row {k} DOF {i}");
        }
    }
    assert_eq!(s.columns, ["t", "x", "y", "z", "phi", "theta", "psi"].map(String::from));
    assert_eq!(s.units, ["s", "m", "m", "m", "rad", "rad", "rad"].map(String::from));
    // a named index, other order, extra columns and a byte-order mark change nothing
    let mut text = String::from("\u{FEFF}frame;psi;theta;phi;z;y;x;note;time\n");
    for k in 0..501 {
        let r = row(k);
        text += &format!("{k};{};{};{};{};{};{};\"a; b\";{}\n", r[6], r[5], r[4], r[3], r[2], r[1], r[0]);
    }
    let other = parse(&text).unwrap();
    assert_eq!(other.times, s.times);
    assert_eq!(other.poses, s.poses);
}

#[test]
fn units_in_the_header_are_converted_to_si() {
    let text = "t [ms],x [mm],y_cm,z(m),phi [deg],theta_mrad,psi/°\n\
                0,1,2,0.5,90,10,180\n\
                10,2,3,0.51,45,20,-90\n\
                20,3,4,0.52,0,30,0\n\
                30,4,5,0.53,1,40,0\n\
                40,5,6,0.54,2,50,0\n\
                50,6,7,0.55,3,60,0\n";
    let s = parse(text).unwrap();
    let want_t = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05];
    for (t, w) in s.times.iter().zip(want_t) {
        assert!((t - w).abs() < 1e-15, "{t} vs {w}");
    }
    let want = [0.002, 0.03, 0.51, PI / 4.0, 0.02, -PI / 2.0];
    for i in 0..6 {
        assert!((s.poses[1][i] - want[i]).abs() < 1e-15, "DOF {i}: {} vs {}", s.poses[1][i], want[i]);
    }
    assert_eq!(s.units, ["ms", "mm", "cm", "m", "deg", "mrad", "°"].map(String::from));
    // white space separated, units after a space
    let text =
        "time [s] x [mm] y [mm] z [mm] phi theta psi\n".to_string() + &(0..6).map(|k| format!("{} {} 0 500 0 0 0\n", k as f64 * 0.1, k)).collect::<String>();
    let s = parse(&text).unwrap();
    assert!((s.poses[3][0] - 0.003).abs() < 1e-15 && (s.poses[3][2] - 0.5).abs() < 1e-15);
    // picked by position or by header cell; units still from the header
    let text = "a,b [mm],c,d,e,f,g,h\n".to_string() + &(0..6).map(|k| format!("{k},{},0,0,0,0,0,{}\n", k * 10, k as f64 * 0.5)).collect::<String>();
    let columns =
        Some(vec![Column::Index(7), Column::Name("B [MM]".into()), Column::Index(2), Column::Index(3), Column::Index(4), Column::Index(5), Column::Index(6)]);
    let s = parse_trajectory_csv(&text, "picked.csv", &CsvOptions { columns, delimiter: None }).unwrap();
    assert_eq!(s.times[2], 1.0);
    assert!((s.poses[2][0] - 0.02).abs() < 1e-15);
}

#[test]
fn ambiguous_and_broken_files_are_refused_naming_what_was_found() {
    let six = (0..6).map(|k| format!("{},0,0,0.5,0,0,0", k as f64 * 0.1)).collect::<Vec<_>>();
    let with_header = |header: &str| format!("{header}\n{}\n", six.join("\n"));
    // no header and an index column: 8 fields are not the 7 expected
    let no_header = (0..6).map(|k| format!("{k},{},0,0,0.5,0,0,0", k as f64 * 0.1)).collect::<Vec<_>>().join("\n");
    let e = message(&no_header);
    assert!(e.contains("traj.csv") && e.contains("no header line and 8 fields") && e.contains("expected exactly 7"), "{e}");
    // header naming x twice, header missing psi, unknown or wrong unit
    let e = message(&with_header("t,x,y,z,phi,theta,x [mm]"));
    assert!(e.contains("both name x"), "{e}");
    let e = message(&with_header("t,x,y,z,phi,theta,yaw"));
    assert!(e.contains("no column named psi") && e.contains("'yaw'"), "{e}");
    let e = message(&with_header("t,x [inch],y,z,phi,theta,psi"));
    assert!(e.contains("'x [inch]'") && e.contains("unit 'inch'") && e.contains("a length: m, cm, mm, um"), "{e}");
    let e = message(&with_header("t,x,y,z,phi [mm],theta,psi"));
    assert!(e.contains("an angle"), "{e}");
    // times that do not increase, a non-finite value, a decimal comma, a ragged row
    let mut rows = six.clone();
    rows[3] = "0.2,0,0,0.5,0,0,0".into();
    let e = message(&format!("t,x,y,z,phi,theta,psi\n{}", rows.join("\n")));
    assert!(e.contains("line 5: t = 0.2 s is not later than t = 0.2 s on line 4"), "{e}");
    rows = six.clone();
    rows[2] = "0.2,nan,0,0.5,0,0,0".into();
    let e = message(&format!("t,x,y,z,phi,theta,psi\n{}", rows.join("\n")));
    assert!(e.contains("line 4, column 2 ('x')") && e.contains("not a finite number"), "{e}");
    let e = message("t;x;y;z;phi;theta;psi\n0;0,5;0;0;0;0;0\n");
    assert!(e.contains("decimal comma"), "{e}");
    rows = six.clone();
    rows[4] = "0.4,0,0,0.5,0,0".into();
    let e = message(&format!("t,x,y,z,phi,theta,psi\n{}", rows.join("\n")));
    assert!(e.contains("line 6 has 6 fields, the header line has 7"), "{e}");
    // millimetres without a unit
    let e = message(&format!("t,x,y,z,phi,theta,psi\n{}", (0..6).map(|k| format!("{k},0,0,500,0,0,0\n")).collect::<String>()));
    assert!(e.contains("z = 500 m") && e.contains("'z [mm]'"), "{e}");
    // empty, only a header, too few rows, negative start
    assert!(message("").contains("has no data"));
    assert!(message("# only a comment\n\n").contains("has no data"));
    assert!(message("t,x,y,z,phi,theta,psi\n").contains("0 rows of samples: expected at least 6"));
    let e = message(&format!("t,x,y,z,phi,theta,psi\n-1,0,0,0,0,0,0\n{}", six.join("\n")));
    assert!(e.contains("line 2: t = -1 s: expected the first time >= 0"), "{e}");
    // the row cap
    let mut big = String::from("t,x,y,z,phi,theta,psi\n");
    for k in 0..=1_000_000 {
        big += &format!("{k}e-5,0,0,0,0,0,0\n");
    }
    let e = message(&big);
    assert!(e.contains("line 1000002: more than 1000000 rows"), "{e}");
}

#[test]
fn files_are_read_with_their_path_in_every_error() {
    let dir = std::env::temp_dir().join(format!("servohex-signals-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pandas.csv");
    std::fs::write(&path, pandas_text(501)).unwrap();
    let s = read_trajectory_csv(&path, &CsvOptions::default()).unwrap();
    assert!((s.times[500] - 5.0).abs() < 1e-12);
    let latin1 = dir.join("latin1.csv");
    std::fs::write(&latin1, b"t,x,y,z,\xe6,theta,psi\n").unwrap();
    let e = read_trajectory_csv(&latin1, &CsvOptions::default()).unwrap_err();
    assert!(matches!(&e, Error::File { path, .. } if path.ends_with("latin1.csv")), "{e:?}");
    assert!(e.to_string().contains("not UTF-8") && e.to_string().contains("line 1"), "{e}");
    let e = read_trajectory_csv(dir.join("missing.csv"), &CsvOptions::default()).unwrap_err();
    assert!(e.to_string().contains("missing.csv: cannot be read"), "{e}");
}
