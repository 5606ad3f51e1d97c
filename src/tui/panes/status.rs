//! The two bottom lines: the last message, then the keys that work now and the pace.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use crate::core::reduction::EmdRun;
use crate::sim::session::Pending;
use crate::tui::app::{Audience, FlashKind, Link, Screen, Ui, Visible};
use crate::tui::keymap::Action;

/// The bottom lines: the status message, the keys of the moment, and what the session is
/// doing — the console's own state and its link's, as the viewer may see them.
pub struct StatusLine<'a> {
    pub ui: &'a Ui,
    pub link: &'a Link,
    pub vis: &'a Visible,
    /// The seat whose step is pending, if it is a person's.
    pub human_seat: Option<usize>,
    /// That person may answer "about equal".
    pub ties: bool,
    /// The pace of simulated seats, in ms a step.
    pub pace_ms: u64,
}

/// A full-belief EMD under way, in a few words: its size, how much of the mass the solver
/// has placed (then that it is lowering the cost), and the seconds so far beside the
/// estimate.
fn emd_progress(run: &EmdRun) -> String {
    let elapsed = run.started.elapsed().as_secs_f64();
    let stage = match run.progress {
        None => String::new(),
        Some(p) if p.artificial > 0.0 => {
            format!(" {:.0}% placed", 100.0 * (1.0 - p.artificial))
        }
        Some(_) => " optimising".into(),
    };
    format!(
        "EMD {}×{}:{stage} {elapsed:.0}/~{:.0} s",
        run.sources,
        run.targets,
        run.estimate_s.max(1.0)
    )
}

const SPINNER: [&str; 10] = ["⠋", "⠙", "⠹", "⠸", "⠼", "⠴", "⠦", "⠧", "⠇", "⠏"];

impl Widget for StatusLine<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (ui, link) = (self.ui, self.link);
        let audience = link.audience();
        let host = audience == Audience::Host;
        let t = &ui.theme.status;
        let flash = match &self.vis.flash {
            Some(f) => Line::from(Span::styled(
                format!(" {}", f.text),
                match f.kind {
                    FlashKind::Info => t.flash,
                    FlashKind::Warning => t.busy,
                    FlashKind::Error => t.error,
                },
            )),
            None => Line::from(""),
        };
        let k = |a: Action| ui.keymap.hint(a);
        let mut hints: Vec<(String, &str)> = Vec::new();
        // The keys of the moment come first; of the rest, as many as fit, help always.
        let mut general: Vec<(String, &str)> = Vec::new();
        if ui.confirm_quit {
            hints.push(("y".into(), "quit"));
            hints.push(("any other key".into(), "back to the session"));
        } else if ui.help {
            hints.push((k(Action::Help), "close help"));
        } else {
            match &ui.screen {
                Screen::Setup(_) => {
                    hints.extend([
                        ("↑↓".into(), "field"),
                        ("←→".into(), "change"),
                        ("Enter".into(), "start"),
                        ("Esc".into(), "back"),
                    ]);
                }
                Screen::Handoff { .. } => hints.push((k(Action::Confirm), "start my turn")),
                // The experimenter's overview: the host's keys, quitting among them so that
                // a computation's progress on the right never hides it (room is left for
                // more).
                Screen::Session if host => hints.extend([
                    ("1–9".into(), "seat ⇄ sim"),
                    ("x 1–9".into(), "free seat"),
                    (k(Action::Pause), if ui.paused { "resume" } else { "pause" }),
                    (k(Action::Quit), "quit"),
                ]),
                Screen::Session => match (&link.view.pending, self.human_seat) {
                    (Pending::Answer { .. }, Some(_)) => {
                        hints.extend([(k(Action::PreferA), "A"), (k(Action::PreferB), "B")]);
                        if self.ties {
                            hints.push((k(Action::AboutEqual), "about equal"));
                        }
                        hints.push((k(Action::CantTell), "can't tell"));
                    }
                    (Pending::Teach { .. }, Some(_)) if ui.compose.is_some() => hints.extend([
                        ("↑↓".into(), "feature"),
                        ("←→".into(), "±0.1"),
                        (k(Action::PreferA), "prefer A"),
                        (k(Action::PreferB), "prefer B"),
                        (k(Action::Back), "cancel"),
                    ]),
                    (Pending::Teach { .. }, Some(_)) => hints.extend([
                        ("↑↓".into(), "pick"),
                        (k(Action::PreferA), "prefer A"),
                        (k(Action::PreferB), "prefer B"),
                        (k(Action::Compose), "compose"),
                    ]),
                    _ if audience.participant() => {}
                    _ => hints.extend([
                        (k(Action::Pause), if ui.paused { "resume" } else { "pause" }),
                        (k(Action::Step), "step"),
                        ("+/-".into(), "pace"),
                    ]),
                },
            }
            // The setup form takes every other key itself.
            if matches!(ui.screen, Screen::Setup(_)) {
                general.push(("ctrl-c".into(), "quit"));
            } else {
                general.extend([(k(Action::Help), "help"), (k(Action::NextTab), "tab")]);
                // The host's bar has quitting among its own keys.
                if !(host && matches!(ui.screen, Screen::Session)) {
                    general.push((k(Action::Quit), "quit"));
                }
                // `tomteach demo`'s own keys, after quitting: they go first when the bar
                // is short.
                if ui.demo && matches!(ui.screen, Screen::Session) {
                    general.extend([
                        (k(Action::NextCondition), "condition"),
                        (k(Action::NewSeed), "reseed"),
                    ]);
                }
                if audience == Audience::Console {
                    general.push((k(Action::FillIn), "fill in"));
                }
            }
        }
        let mut right = Vec::new();
        if link.busy > 0 {
            let run = link.emd_meter.as_ref().and_then(|m| m.current());
            right.push(Span::styled(
                format!(
                    " {} {} ",
                    SPINNER[link.spinner % SPINNER.len()],
                    match run {
                        // A participant is told how long, not what is being solved.
                        Some(r) if audience.plain() => format!(
                            "working {:.0}/~{:.0} s",
                            r.started.elapsed().as_secs_f64(),
                            r.estimate_s.max(1.0)
                        ),
                        Some(r) => emd_progress(&r),
                        None => "computing".into(),
                    }
                ),
                t.busy,
            ));
        }
        if link.dropped > 0 {
            // Answer keys typed for a query already answered (see the app's docs).
            let n = link.dropped;
            right.push(Span::styled(
                format!(" {n} answer key{} dropped ", if n == 1 { "" } else { "s" }),
                t.busy,
            ));
        }
        if ui.paused && audience.participant() {
            right.push(Span::styled(" Paused by the experimenter ", t.paused));
        } else if ui.paused {
            right.push(Span::styled(" PAUSED ", t.paused));
        }
        if audience == Audience::Console {
            right.push(Span::styled(
                format!(" pace {:.2}s ", self.pace_ms as f64 / 1000.0),
                t.text,
            ));
        }
        let right_w: usize = right.iter().map(|s| s.content.chars().count()).sum();
        let hint_w = |(key, what): &(String, &str)| key.chars().count() + what.chars().count() + 2;
        let room = (area.width as usize).saturating_sub(right_w);
        let mut used: usize = hints.iter().map(hint_w).sum();
        let mut keep = vec![false; general.len()];
        for (i, h) in general.iter().enumerate() {
            if used + hint_w(h) <= room {
                used += hint_w(h);
                keep[i] = true;
            }
        }
        for (i, h) in general.into_iter().enumerate() {
            if keep[i] {
                hints.push(h);
            }
        }
        let mut spans = Vec::new();
        for (key, what) in hints {
            spans.push(Span::styled(format!(" {key}"), t.key));
            spans.push(Span::styled(format!(" {what}"), t.text));
        }
        let [flash_area, keys_area] = ratatui::layout::Layout::vertical([
            ratatui::layout::Constraint::Min(1),
            ratatui::layout::Constraint::Length(1),
        ])
        .areas(area);
        Paragraph::new(flash)
            .wrap(ratatui::widgets::Wrap { trim: false })
            .render(flash_area, buf);
        let keys_w = (keys_area.width as usize).saturating_sub(right_w) as u16;
        let [l, r] = ratatui::layout::Layout::horizontal([
            ratatui::layout::Constraint::Length(keys_w),
            ratatui::layout::Constraint::Min(0),
        ])
        .areas(keys_area);
        Paragraph::new(Line::from(spans)).render(l, buf);
        Paragraph::new(Line::from(right)).render(r, buf);
    }
}
