//! The authors' golden alog (moos-ivp-learn `resources/test/alog.test`, written by pLogger) is
//! read exactly, and writing its postings back with our writer gives the same bytes.

mod common;

use mission_files::alog::{AlogItem, AlogReader, AlogValue, AlogWriter, ValueKind};

fn golden() -> Vec<u8> {
    let p = common::data_dir().join("moos-ivp-learn/resources/test/alog.test");
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn golden_alog_header_and_entries_parse_exactly() {
    let bytes = golden();
    let r = AlogReader::new(&bytes[..]).unwrap();
    let h = r.header().clone();
    assert_eq!(
        h.log_file,
        "./XLOG_SHORESIDE_3_7_2025_____13_54_50/XLOG_SHORESIDE_3_7_2025_____13_54_50.alog"
    );
    assert_eq!(h.opened_on, "Wed Dec 31 19:00:00 1969");
    assert_eq!(h.logstart, Some(17515652902.79272));
    assert!(!h.datatype_marking);
    let items: Vec<AlogItem> = r.map(|i| i.unwrap()).collect();
    let entries: Vec<_> = items
        .iter()
        .map(|i| match i {
            AlogItem::Entry(e) => e,
            AlogItem::Problem(p) => panic!("golden alog: {p}"),
        })
        .collect();
    assert_eq!(entries.len(), 94);
    let first = entries[0];
    assert_eq!(first.line, 6);
    assert_eq!(first.time, 674.91109);
    assert_eq!(first.time_text, "674.91109");
    assert_eq!(first.var, "NODE_REPORT");
    assert_eq!(first.src, "pNodeReporter");
    assert_eq!(first.kind, ValueKind::Unknown);
    assert!(first.complete);
    assert_eq!(
        first.value_str(),
        "NAME=abe,X=47.59,Y=-49.46,SPD=1.12,HDG=122.11,DEP=0,LAT=42.35800138,LON=-71.08685579,\
         TYPE=KAYAK,COLOR=yellow,MODE=MODE@ACTIVE:SURVEYING,ALLSTOP=clear,INDEX=5734,\
         YAW=-0.5604131,TIME=17515653577.7,LENGTH=3"
    );
    let last = entries[93];
    assert_eq!(last.time, 685.96558);
    assert!(last.value_str().contains("INDEX=5827"));
    // Times ascend, every posting is a node report from pNodeReporter.
    assert!(entries.windows(2).all(|w| w[0].time <= w[1].time));
    assert!(entries.iter().all(|e| e.var == "NODE_REPORT" && e.src == "pNodeReporter"));
}

#[test]
fn golden_alog_rewritten_by_our_writer_is_byte_identical() {
    let bytes = golden();
    let r = AlogReader::new(&bytes[..]).unwrap();
    let h = r.header().clone();
    let mut w = AlogWriter::new(Vec::new());
    w.write_header(&h.log_file, &h.opened_on, h.logstart.unwrap()).unwrap();
    for item in r {
        let AlogItem::Entry(e) = item.unwrap() else { panic!("problem line") };
        w.write_entry(e.time, &e.var, &e.src, AlogValue::Str(&e.value_str())).unwrap();
    }
    let out = w.into_inner().unwrap();
    if out != bytes {
        let (a, b) = (String::from_utf8_lossy(&out), String::from_utf8_lossy(&bytes));
        for (n, (x, y)) in a.lines().zip(b.lines()).enumerate() {
            assert_eq!(x, y, "line {}", n + 1);
        }
        panic!("lengths differ: ours {} golden {}", out.len(), bytes.len());
    }
}

#[test]
fn golden_alog_cut_mid_line_keeps_every_whole_entry() {
    let bytes = golden();
    // Cut in the middle of the 50th posting (line 55; starts[k] begins line k + 2).
    let starts: Vec<usize> =
        bytes.iter().enumerate().filter(|(_, b)| **b == b'\n').map(|(i, _)| i + 1).collect();
    let cut = starts[4 + 49] + 60;
    let r = AlogReader::new(&bytes[..cut]).unwrap();
    let items: Vec<AlogItem> = r.map(|i| i.unwrap()).collect();
    assert_eq!(items.len(), 50);
    let AlogItem::Entry(last) = &items[49] else { panic!("last item is not an entry") };
    assert!(!last.complete);
    assert!(items[..49].iter().all(|i| matches!(i, AlogItem::Entry(e) if e.complete)));
}
