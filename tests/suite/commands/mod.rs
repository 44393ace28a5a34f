//! The `stickleg` program driven as a user drives it: every command, its
//! refusals, its folders and records.

mod batch;
mod batch_inputs;
mod bodies;
mod cli;
mod export;
mod export_neuron;
mod folders;
mod limits;
mod messages;
mod records;
mod refusals;
mod view;
