//! The global sparse matrix: its pattern (fixed for a model, so the symbolic LU factorisation is
//! computed once and reused for every Newton iteration and time step) and the faer LU solve.

use std::collections::BTreeSet;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::lu::supernodal::{self, SupernodalLu, SymbolicSupernodalLu};
use faer::sparse::linalg::{colamd, qr};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

/// Slot indices, into the value array, of the first row of each of the six columns of a 6×6 block
/// (the six rows of a block are contiguous in each column).
pub type BlockSlots = [usize; 6];

/// Column-compressed pattern of the iteration matrix, organised in node blocks plus constraint
/// rows and columns. Unknowns: 6 per node, then one per constraint equation.
#[derive(Debug, Clone)]
pub struct Pattern {
    /// Number of unknowns (rows and columns): 6 per node, then one per constraint equation.
    pub size: usize,
    node_count: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Per block column j, its node blocks (i, slots) sorted by i: a lookup is a search among a
    /// handful (assembly asks for every element, constraint and load block each iteration).
    blocks: Vec<Vec<(usize, BlockSlots)>>,
}

impl Pattern {
    /// `pairs`: node blocks (i, j) that may be non-zero (both orders are added);
    /// `equation_nodes[k]`: the nodes constraint equation k depends on.
    pub fn new(node_count: usize, pairs: &[(usize, usize)], equation_nodes: &[Vec<usize>]) -> Self {
        let size = 6 * node_count + equation_nodes.len();
        let mut block_set: BTreeSet<(usize, usize)> = (0..node_count).map(|i| (i, i)).collect();
        for &(i, j) in pairs {
            block_set.insert((i, j));
            block_set.insert((j, i));
        }
        // Per column: node blocks by block column, then constraint rows.
        let mut col_blocks: Vec<Vec<usize>> = vec![Vec::new(); node_count];
        for &(i, j) in &block_set {
            col_blocks[j].push(i);
        }
        let mut col_eqs: Vec<Vec<usize>> = vec![Vec::new(); node_count];
        let mut eq_nodes_sorted = Vec::with_capacity(equation_nodes.len());
        for (k, nodes) in equation_nodes.iter().enumerate() {
            let mut n = nodes.clone();
            n.sort_unstable();
            n.dedup();
            for &j in &n {
                col_eqs[j].push(k);
            }
            eq_nodes_sorted.push(n);
        }
        let mut col_ptr = Vec::with_capacity(size + 1);
        let mut row_idx = Vec::new();
        let mut blocks: Vec<Vec<(usize, BlockSlots)>> = col_blocks
            .iter()
            .map(|rows| rows.iter().map(|&i| (i, [0; 6])).collect())
            .collect();
        col_ptr.push(0);
        for j in 0..node_count {
            for c in 0..6 {
                for (b, &i) in col_blocks[j].iter().enumerate() {
                    blocks[j][b].1[c] = row_idx.len();
                    row_idx.extend(6 * i..6 * i + 6);
                }
                for &k in &col_eqs[j] {
                    row_idx.push(6 * node_count + k);
                }
                col_ptr.push(row_idx.len());
            }
        }
        for nodes in &eq_nodes_sorted {
            for &i in nodes {
                row_idx.extend(6 * i..6 * i + 6);
            }
            col_ptr.push(row_idx.len());
        }
        Self {
            size,
            node_count,
            col_ptr,
            row_idx,
            blocks,
        }
    }

    /// Row indices of column `col`.
    pub fn column(&self, col: usize) -> impl Iterator<Item = usize> + '_ {
        self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]]
            .iter()
            .copied()
    }

    /// Values of column `col` from a value array in this pattern's order.
    pub fn column_values<'v>(
        &self,
        col: usize,
        values: &'v [f64],
    ) -> impl Iterator<Item = f64> + 'v {
        values[self.col_ptr[col]..self.col_ptr[col + 1]]
            .iter()
            .copied()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Slots of node block (i, j) (block row i, block column j), if it is in the pattern.
    pub fn block(&self, i: usize, j: usize) -> Option<BlockSlots> {
        let column = self.blocks.get(j)?;
        column
            .binary_search_by_key(&i, |&(row, _)| row)
            .ok()
            .map(|k| column[k].1)
    }

    /// Slot of entry (row, col), by binary search in the column.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (lo, hi) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[lo..hi]
            .binary_search(&row)
            .ok()
            .map(|p| lo + p)
    }

    /// Slots of constraint equation k's row in the six columns of node j.
    pub fn equation_row_slots(&self, k: usize, j: usize) -> Option<BlockSlots> {
        let row = 6 * self.node_count + k;
        let mut out = [0; 6];
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.slot(row, 6 * j + c)?;
        }
        Some(out)
    }

    /// Slot of node i's first row in constraint equation k's column (rows are contiguous).
    pub fn equation_column_slot(&self, k: usize, i: usize) -> Option<usize> {
        self.slot(6 * i, 6 * self.node_count + k)
    }
}

/// Sparse LU with the symbolic analysis done once per pattern: faer's supernodal LU with partial
/// pivoting, driven through its lower-level functions so that Aᵀ, which the numeric
/// factorisation reads beside A, is gathered through a map built once instead of transposed at
/// every factorisation (the same column ordering, COLAMD, as faer's `factorize_symbolic_lu`).
pub struct SparseLu {
    structure: SymbolicSparseColMat<usize>,
    transpose: SymbolicSparseColMat<usize>,
    /// Slot in A's value array of each entry of Aᵀ, in Aᵀ's column-compressed order.
    transpose_source: Vec<usize>,
    transpose_values: Vec<f64>,
    col_perm: [Vec<usize>; 2],
    row_perm: [Vec<usize>; 2],
    symbolic: SymbolicSupernodalLu<usize>,
    numeric: SupernodalLu<usize, f64>,
    scratch: MemBuffer,
    factored: bool,
}

/// The numeric factorisation failed: the matrix is singular to working precision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularMatrix;

impl SparseLu {
    /// The symbolic analysis of `pattern` (COLAMD ordering, column elimination tree, supernodal
    /// structure), done once; `factor` then works on values only.
    pub fn new(pattern: &Pattern) -> Self {
        let n = pattern.size;
        let nnz = pattern.row_idx.len();
        let structure = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_ptr.clone(),
            None,
            pattern.row_idx.clone(),
        );
        // Aᵀ by a counting sort over A's columns in order, so each of its columns is sorted too.
        let mut t_ptr = vec![0usize; n + 1];
        for &r in &pattern.row_idx {
            t_ptr[r + 1] += 1;
        }
        for r in 0..n {
            t_ptr[r + 1] += t_ptr[r];
        }
        let mut next = t_ptr.clone();
        let mut t_idx = vec![0usize; nnz];
        let mut transpose_source = vec![0usize; nnz];
        for c in 0..n {
            for slot in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
                let r = pattern.row_idx[slot];
                t_idx[next[r]] = c;
                transpose_source[next[r]] = slot;
                next[r] += 1;
            }
        }
        let transpose = SymbolicSparseColMat::new_checked(n, n, t_ptr, None, t_idx);
        // The pattern is valid by construction (sorted, in-range rows), so the analysis cannot fail
        // except by exhausting memory, which is not recoverable here either.
        let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
        let mut etree = vec![0usize; n];
        let mut post = vec![0usize; n];
        let mut col_counts = vec![0usize; n];
        let mut min_col = vec![0usize; n];
        let analysis = StackReq::any_of(&[
            colamd::order_scratch::<usize>(n, n, nnz),
            qr::col_etree_scratch::<usize>(n, n),
            qr::postorder_scratch::<usize>(n),
            qr::column_counts_aat_scratch::<usize>(n, n),
            supernodal::factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
        ]);
        let mut buffer = MemBuffer::new(analysis);
        colamd::order(
            &mut fwd,
            &mut inv,
            structure.as_ref(),
            Default::default(),
            MemStack::new(&mut buffer),
        )
        .expect("column ordering of a well-formed pattern");
        let col_perm = PermRef::new_checked(&fwd, &inv, n);
        let tree = qr::col_etree(
            structure.as_ref(),
            Some(col_perm),
            &mut etree,
            MemStack::new(&mut buffer),
        );
        qr::postorder(&mut post, tree, MemStack::new(&mut buffer));
        qr::column_counts_ata(
            &mut col_counts,
            &mut min_col,
            transpose.as_ref(),
            Some(col_perm),
            tree,
            &post,
            MemStack::new(&mut buffer),
        );
        let symbolic = supernodal::factorize_supernodal_symbolic_lu(
            structure.as_ref(),
            Some(col_perm),
            &min_col,
            tree,
            &col_counts,
            MemStack::new(&mut buffer),
            Default::default(),
        )
        .expect("symbolic LU of a well-formed pattern");
        let req = supernodal::factorize_supernodal_numeric_lu_scratch::<usize, f64>(
            &symbolic,
            Default::default(),
        )
        .or(supernodal::solve_in_place_scratch::<usize, f64>(
            n,
            1,
            Par::Seq,
        ));
        Self {
            structure,
            transpose,
            transpose_source,
            transpose_values: vec![0.0; nnz],
            col_perm: [fwd, inv],
            row_perm: [vec![0; n], vec![0; n]],
            symbolic,
            numeric: SupernodalLu::new(),
            scratch: MemBuffer::new(req),
            factored: false,
        }
    }

    /// Numeric factorisation of the matrix with the pattern's structure and these values.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SingularMatrix> {
        self.factored = false;
        for (t, &slot) in self.transpose_values.iter_mut().zip(&self.transpose_source) {
            *t = values[slot];
        }
        let n = self.structure.nrows();
        let a = SparseColMatRef::new(self.structure.as_ref(), values);
        let at = SparseColMatRef::new(self.transpose.as_ref(), &self.transpose_values);
        let [fwd, inv] = &self.col_perm;
        let [row_fwd, row_inv] = &mut self.row_perm;
        supernodal::factorize_supernodal_numeric_lu(
            row_fwd,
            row_inv,
            &mut self.numeric,
            a,
            at,
            PermRef::new_checked(fwd, inv, n),
            &self.symbolic,
            Par::Seq,
            MemStack::new(&mut self.scratch),
            Default::default(),
        )
        .map_err(|_| SingularMatrix)?;
        self.factored = true;
        Ok(())
    }

    /// Solves in place with the last factorisation.
    pub fn solve(&mut self, rhs: &mut [f64]) {
        assert!(self.factored, "solve before a successful factorisation");
        let n = rhs.len();
        let [fwd, inv] = &self.col_perm;
        let [row_fwd, row_inv] = &self.row_perm;
        self.numeric.solve_in_place_with_conj(
            PermRef::new_checked(row_fwd, row_inv, n),
            PermRef::new_checked(fwd, inv, n),
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}
