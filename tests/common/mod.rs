//! Shared helpers for the integration tests: decks are read from configs/decks/.
#![allow(dead_code)]

use flapsweep::deck::{Deck, ModelDeck};
use flapsweep::run::{run_deck, RunOutput};

pub fn deck_text(name: &str) -> String {
    let path = format!("{}/configs/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

pub fn deck(name: &str) -> Deck {
    Deck::parse(&deck_text(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

pub fn build(deck: &Deck) -> ModelDeck {
    deck.build().unwrap_or_else(|e| panic!("{e}"))
}

pub fn run(deck: &Deck) -> RunOutput {
    run_deck(&build(deck), Vec::new(), &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

pub fn last(v: &[[f64; 3]]) -> [f64; 3] {
    *v.last().expect("at least one recorded step")
}
