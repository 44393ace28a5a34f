//! Model files and what is built from them: the loader, the first format,
//! neuron kinds, the network, the joints table, the settled start.

mod bodies;
mod body_runs;
mod coordination;
mod files;
mod first_format;
mod fuzz;
mod joint_table;
mod joints;
mod network;
mod neuron_kind;
mod start;
