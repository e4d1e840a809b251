"""The model: the genes and their bounds (genes), a genome of gene codes (genome), its
versioned XML file (genome_xml), the profiles that fix a gene table (profile), and the check
of a genome file (validate)."""
