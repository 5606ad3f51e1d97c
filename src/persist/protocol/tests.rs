use super::*;
use crate::sim::questionnaire::{Answer, Form};

/// A study directory with the paper's design, `edit` applied to its protocol.
fn study(edit: impl FnOnce(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    init(&dir).unwrap();
    let path = dir.join(PROTOCOL);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, edit(text)).unwrap();
    (tmp, dir)
}

fn refused(edit: impl FnOnce(String) -> String) -> String {
    let (_tmp, dir) = study(edit);
    Protocol::load(&dir).unwrap_err().to_string()
}

#[test]
fn the_papers_design_is_written_and_reads_back_as_the_paper_says() {
    let (_tmp, dir) = study(|t| t);
    let p = Protocol::load(&dir).unwrap();
    assert_eq!(
        p.conditions,
        [
            Condition::Evr,
            Condition::Uninformed,
            Condition::Mean,
            Condition::Tom2
        ]
    );
    assert_eq!(p.order, OrderDesign::Williams);
    assert_eq!((p.design.len(), p.teams), (4, 8));
    assert_eq!(p.seats, [true, true]);
    assert_eq!(p.scenario.name, "table");
    assert_eq!(p.dropout, Dropout::Simulate { after_s: 120 });
    // Every block asks what the learner believes as each turn starts and at the end.
    assert_eq!(p.probes.to_string(), "weights@handoff,prediction@end");
    let Stage::Block(block) = &p.stages(&p.conditions)[1] else {
        panic!()
    };
    assert_eq!(p.block_config(block, 0).probes, p.probes);
    assert!(matches!(p.pages[0], Page::Consent { ref text } if text.contains("agree")));
    assert!(p.pages.contains(&Page::Blocks {
        after: vec![Instrument::Tlx]
    }));
    // A study directory is made once.
    let again = init(&dir).unwrap_err().to_string();
    assert!(again.contains("already exists"), "{again}");
}

#[test]
fn each_mistake_is_named_with_its_file_and_line() {
    let cases: [(&str, &str, &str); 11] = [
        ("kind = \"debrief\"", "kind = \"survey\"", "line 61: page kind `survey` is not one of"),
        ("\"mean\", \"tom2\"]", "\"mean\", \"tom3\"]", "line 19: unknown variant `tom3`"),
        ("teams = 8 ", "teams = 6 ", "line 21: 6 teams do not fill whole rounds of the williams design (4 orders): write 4 or 8"),
        ("text = \"texts/debrief.txt\"", "text = \"texts/thanks.txt\"", "line 62: text file"),
        ("instrument = \"sus\"", "instrument = \"nps\"", "line 58: instrument `nps` is neither built in"),
        ("[\"person\", \"person\"]", "[\"person\", \"robot\"]", "line 10: seat `robot`: write \"person\" or \"sim\""),
        ("\"evr\", \"uninformed\"", "\"evr\", \"evr\"", "line 19: condition `evr` is listed twice"),
        ("scenario = \"table\"", "scenario = \"kitchen.toml\"", "line 6: scenario `kitchen.toml` is neither built in"),
        ("after_s = 120\n", "\n", "line 28: `policy = \"simulate\"` needs `after_s`"),
        ("\"fixed:1\"", "\"often:2\"", "line 13: `statements`: unknown statement policy 'often:2'"),
        ("weights@handoff,", "weights@lunch,", "line 15: `probes`: 'lunch' is not a moment"),
    ];
    for (from, to, want) in cases {
        let e = refused(|t| {
            assert!(t.contains(from), "{from}");
            t.replacen(from, to, 1)
        });
        assert!(
            e.contains("protocol.toml, ") && e.contains(want),
            "{to}: {e}"
        );
    }
}

#[test]
fn a_fixed_design_lists_orders_of_every_condition_once() {
    let fixed = |orders: &'static str| {
        move |t: String| {
            t.replace(
                "order = \"williams\"",
                &format!("order = \"fixed\"\norders = {orders}"),
            )
        }
    };
    let (_tmp, dir) = study(fixed(
        "[[\"evr\", \"uninformed\", \"mean\", \"tom2\"], [\"tom2\", \"mean\", \"uninformed\", \"evr\"]]",
    ));
    let p = Protocol::load(&dir).unwrap();
    assert_eq!(p.design.order(1), vec![3, 2, 1, 0]);
    let e = refused(fixed("[[\"evr\", \"mean\", \"mean\", \"tom2\"]]"));
    assert!(
        e.contains("order 1 is not every condition once: evr, mean, mean, tom2"),
        "{e}"
    );
    let e = refused(|t| t.replace("order = \"williams\"", "order = \"fixed\""));
    assert!(e.contains("needs `orders`"), "{e}");
    let e = refused(|t| t.replace("order = \"williams\"", "order = \"latin\"\norders = []"));
    assert!(
        e.contains("`orders` is only read with `order = \"fixed\"`"),
        "{e}"
    );
}

#[test]
fn a_protocol_needs_its_blocks_and_a_person() {
    let e = refused(|t| {
        t.replace("kind = \"blocks\"", "kind = \"questionnaire\"")
            .replace("after = [\"tlx\"]", "instrument = \"tlx\"")
    });
    assert!(e.contains("no `blocks` page"), "{e}");
    let e = refused(|t| t.replace("[\"person\", \"person\"]", "[\"sim\", \"sim\"]"));
    assert!(e.contains("at least one person seat"), "{e}");
    let e = refused(|t| t.replace("kind = \"practice\"", "kind = \"break\""));
    assert!(e.contains("a `break` page has no `condition`"), "{e}");
}

#[test]
fn the_papers_walk_unrolls_the_blocks_in_the_teams_order_each_followed_by_its_tlx() {
    let (_tmp, dir) = study(|s| s);
    let p = Protocol::load(&dir).unwrap();
    let order = [
        Condition::Tom2,
        Condition::Evr,
        Condition::Mean,
        Condition::Uninformed,
    ];
    let stages = p.stages(&order);
    let shape: Vec<String> = stages
        .iter()
        .map(|s| match s {
            Stage::Pages { pages } => {
                let names: Vec<&str> = pages.iter().map(|p| p.name()).collect();
                names.join("+")
            }
            Stage::Block(b) => format!(
                "{}{}:{}@{:?}",
                if b.practice { "practice " } else { "" },
                b.number,
                b.condition.name(),
                b.position
            ),
        })
        .collect();
    assert_eq!(
        shape,
        [
            "consent+instructions",
            "practice 1:uninformed@None",
            "2:tom2@Some(1)",
            "tlx",
            "3:evr@Some(2)",
            "tlx",
            "4:mean@Some(3)",
            "tlx",
            "5:uninformed@Some(4)",
            "tlx+break+trust+sus+debrief",
        ]
    );
    let Stage::Pages { pages } = &stages[3] else {
        panic!()
    };
    assert_eq!(
        pages[0],
        walk::Page::Questionnaire {
            instrument: Instrument::Tlx,
            block: Some(2)
        }
    );
}

#[test]
fn a_block_that_cannot_be_played_is_refused_before_anyone_takes_part() {
    let e = refused(|s| s.replace("rounds = 12 ", "rounds = 12\nparticles = 3 "));
    assert!(e.contains("block cannot be played"), "{e}");
    assert!(e.contains("particles"), "{e}");
}

/// The paper's protocol with an instrument of its own after each block.
const DEFINED: &str = r#"
[[instrument]]
name = "effort"

[[instrument.item]]
id = "effort"
text = "How much effort did teaching the robot take?"
from = 1
to = 7
low = "very little"
high = "a great deal"

[[instrument.item]]
id = "again"
text = "Would you teach this robot again?"
from = 1
to = 5
low = "never"
high = "gladly"
reverse = true
required = false
"#;

#[test]
fn a_protocol_defines_its_own_instruments_and_places_them_as_any_other() {
    let (_tmp, dir) =
        study(|s| s.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#) + DEFINED);
    let p = Protocol::load(&dir).unwrap();
    let Some(Page::Blocks { after }) = p.pages.iter().find(|p| matches!(p, Page::Blocks { .. }))
    else {
        panic!()
    };
    assert_eq!(after[0], Instrument::Tlx);
    let effort = &after[1];
    assert_eq!(effort.name(), "effort");
    let items = effort.items();
    assert_eq!(
        (
            items.len(),
            items[0].step,
            items[0].required,
            items[1].required
        ),
        (2, 1, true, false)
    );
    assert!(items[1].reverse);
    // Scored as the mean of the keyed answers: 6 and (1 + 5 − 2) = 4.
    let points = [Some(Answer::Point(6)), Some(Answer::Point(2))];
    assert_eq!(effort.score(&points), Ok(Some(5.0)));
    // It travels whole to a participant's terminal and back.
    let json = serde_json::to_string(effort).unwrap();
    assert_eq!(serde_json::from_str::<Instrument>(&json).unwrap(), *effort);
    assert_eq!(serde_json::to_string(&Instrument::Tlx).unwrap(), r#""tlx""#);
}

#[test]
fn a_defined_instruments_mistakes_are_named_with_their_line() {
    let with = |edit: &dyn Fn(&str) -> String| {
        refused(|s| {
            s.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#) + &edit(DEFINED)
        })
    };
    let e = with(&|d| d.replace("low = \"very little\"\n", ""));
    assert!(
        e.contains("item `effort`: it has no anchors: write `low` and `high`"),
        "{e}"
    );
    assert!(e.contains(", line "), "{e}");
    let e = with(&|d| d.replace("to = 7", "to = 1"));
    assert!(e.contains("`from` must be below `to`"), "{e}");
    let e = with(&|d| d.replace("to = 7", "to = 8\nstep = 2"));
    assert!(
        e.contains("step 2 does not divide its scale from 1 to 8"),
        "{e}"
    );
    let e = with(&|d| d.replace("name = \"effort\"", "name = \"tlx\""));
    assert!(e.contains("instrument `tlx` is built in"), "{e}");
    let e = with(&|d| d.replace("id = \"again\"", "id = \"effort\""));
    assert!(e.contains("this id is used twice"), "{e}");
    let e = refused(|s| s.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#));
    assert!(
        e.contains("instrument `effort` is neither built in (tlx, trust, sus) nor defined"),
        "{e}"
    );
}

/// A choice and free text, as a protocol writes them.
const CHOICE_AND_WORDS: &str = r#"
[[instrument.item]]
id = "helped"
text = "What helped you most?"
choices = ["the statements", "my partner", "nothing"]

[[instrument.item]]
id = "comments"
text = "Anything else?"
words = true
required = false
"#;

#[test]
fn a_defined_instrument_may_ask_for_a_choice_or_words() {
    let (_tmp, dir) = study(|s| {
        s.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#) + DEFINED + CHOICE_AND_WORDS
    });
    let p = Protocol::load(&dir).unwrap();
    let Some(Page::Blocks { after }) = p.pages.iter().find(|p| matches!(p, Page::Blocks { .. }))
    else {
        panic!()
    };
    let effort = &after[1];
    let items = effort.items();
    assert_eq!(items.len(), 4);
    let helped = &items[2];
    assert_eq!(
        helped.form,
        Form::Choice {
            options: vec![
                "the statements".into(),
                "my partner".into(),
                "nothing".into()
            ]
        }
    );
    assert_eq!((helped.from, helped.to, helped.step), (1, 3, 1));
    assert_eq!((&*helped.low, &*helped.high), ("the statements", "nothing"));
    assert!(helped.on_scale(3) && !helped.on_scale(4));
    assert_eq!(items[3].form, Form::Text { max_chars: 500 });
    assert!(!items[3].required);
    // The choice and the words are not scored: 6 and (1 + 5 − 2) = 4 as before.
    let answers = [
        Some(Answer::Point(6)),
        Some(Answer::Point(2)),
        Some(Answer::Point(1)),
        Some(Answer::Words("fine".into())),
    ];
    assert_eq!(effort.score(&answers), Ok(Some(5.0)));
    let json = serde_json::to_string(effort).unwrap();
    assert_eq!(serde_json::from_str::<Instrument>(&json).unwrap(), *effort);
    // A built-in item's JSON has no `form` (a scale), so saved walks read as before.
    let tlx = serde_json::to_string(&Instrument::Tlx.items()[0]).unwrap();
    assert!(!tlx.contains("form"), "{tlx}");
}

#[test]
fn a_choice_or_words_written_wrong_is_named_with_its_line() {
    let with = |edit: &dyn Fn(&str) -> String| {
        refused(|s| {
            s.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#)
                + DEFINED
                + &edit(CHOICE_AND_WORDS)
        })
    };
    let e = with(&|d| d.replace(r#""my partner", "nothing""#, ""));
    assert!(
        e.contains("item `helped`: it has 1 choices: write 2 to 9"),
        "{e}"
    );
    assert!(e.contains(", line "), "{e}");
    let e = with(&|d| d.replace(r#""nothing""#, r#""my partner""#));
    assert!(
        e.contains("the choice 'my partner' is written twice"),
        "{e}"
    );
    let e = with(&|d| d.replace(r#""nothing""#, r#"" ""#));
    assert!(e.contains("one of its `choices` is empty"), "{e}");
    let e = with(&|d| d.replace("choices = [", "from = 1\nchoices = ["));
    assert!(e.contains("a choice has only `choices`"), "{e}");
    let e = with(&|d| d.replace("words = true", "words = true\nmax_chars = 0"));
    assert!(e.contains("max_chars = 0: write 1 to 2000"), "{e}");
    let e = with(&|d| d.replace("words = true", "words = true\nlow = \"no\""));
    assert!(e.contains("an item answered in words has no scale"), "{e}");
    let e = with(&|d| d.replace("words = true", "words = true\nchoices = [\"a\", \"b\"]"));
    assert!(e.contains("it has both `choices` and `words`"), "{e}");
    let e = with(&|d| d.replace("words = true\n", ""));
    assert!(e.contains("it has no scale: write `from` and `to`"), "{e}");
}

#[test]
fn only_a_page_of_text_has_a_time() {
    let (_tmp, dir) = study(|s| {
        s.replace(
            "kind = \"break\"\ntext = \"texts/break.txt\"",
            "kind = \"break\"\ntext = \"texts/break.txt\"\ntimeout_s = 120",
        )
    });
    let p = Protocol::load(&dir).unwrap();
    assert!(p.pages.iter().any(|p| matches!(
        p,
        Page::Break {
            timeout_s: Some(120),
            ..
        }
    )));
    let e = refused(|s| {
        s.replace(
            "kind = \"consent\"\n",
            "kind = \"consent\"\ntimeout_s = 5\n",
        )
    });
    assert!(e.contains("a `consent` page has no `timeout_s`"), "{e}");
    let e = refused(|s| s.replace("kind = \"break\"\n", "kind = \"break\"\ntimeout_s = 0\n"));
    assert!(e.contains("`timeout_s` must be at least 1"), "{e}");
}
