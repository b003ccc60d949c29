#pragma once
/// @file generators.hpp
/// Every generator of the property suite, in one place, so that later modules (campaign
/// parsers, estimators) draw from the same families:
///
///  - primitives: uniform integers and doubles that ignore RapidCheck's size (the suite wants
///    the whole range at every case count) and shrink towards simple values (0, the lower
///    bound, the identity matrix);
///  - matrices: orthogonal, well-conditioned with an exact condition number, SPD and PSD with a
///    condition-number bound;
///  - systems: observable LTI pairs (F, H) with a chosen observability index, built in a chain
///    (observability-index canonical) form and hidden by a random similarity and output
///    transform; pairs unobservable by construction with a known number of unobservable
///    directions; generic (F, H) pairs with no structure; either constructed kind;
///  - noise models: random Q parameter bases, identifiable and deliberately not; full LTI
///    models; filtering problems (model, prior, record length, seed); least-squares designs of
///    a constructed rank and condition number;
///  - the seed model's parameters (dt, tau, noise levels, Q_a form) over their whole range;
///  - floating-point inputs for the det:: accuracy checks (all binades, tiny, uniform, next to
///    k pi/2) and data sets cut into shards for the streaming statistics;
///  - text: valid and invalid CSV and TOML inputs of the CLI formats (docs/cli.md, "File formats"),
///    each with the line a parser must name, and invalid `--set` overlays;
///  - small campaign configurations (--set overlays of the seed scenario).
///
/// Every generated struct has a `showValue` overload, and Eigen matrices drawn directly print
/// through the one in gen_primitives.hpp, so a shrunk counterexample prints the matrices it
/// involves at full precision. A few reference numerics (SVD condition numbers, O_t) live in
/// gen_primitives.hpp too, because generators state bounds with them; support.hpp has the
/// assertion helpers.
///
/// The generators are in four parts, each including the one before: gen_primitives.hpp
/// (values, matrices), gen_systems.hpp (LTI pairs, noise bases, models, filtering problems,
/// designs), gen_numerics.hpp (seed parameters, floating-point batches, shards) and
/// gen_text.hpp (CSV, TOML, overlays, recordings, small campaigns).
#include "gen_text.hpp"  // includes gen_numerics, gen_systems, gen_primitives
