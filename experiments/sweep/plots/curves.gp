# Convergence (Fig. 7 style): per-episode metrics of every scheme, the mean
# over seeds as a line and its 95% CI as a band, one panel per metric.
# airs_sweep aggregate runs it as
#   gnuplot -e "dir='OUT'; suffix='_N_A=16'; title='...'; nm=2; metric1='reward'; ylabel1='...'; ..." curves.gp
# reading OUT/curves_<metric><suffix>.csv (episode, then <scheme>_mean, _ci95, _n per scheme)
# and OUT/schemes.txt; writes OUT/curves<suffix>.png.
set terminal pngcairo size (440*nm+60),460 enhanced font "DejaVu Sans,11"
set output dir.'/curves'.suffix.'.png'
set datafile separator ','
set grid
set key top right noenhanced
labels = dir.'/schemes.txt'
ns = int(system("wc -l < '".labels."'"))
label(i) = system(sprintf("sed -n %dp '%s'", i, labels))
set multiplot layout 1,nm title title noenhanced
do for [k=1:nm] {
  f = dir.'/curves_'.value(sprintf('metric%d', k)).suffix.'.csv'
  set xlabel 'episode'
  set ylabel value(sprintf('ylabel%d', k)) noenhanced
  plot for [i=1:ns] f every ::1 using 1:(column(3*i-1)-column(3*i)):(column(3*i-1)+column(3*i)) \
         with filledcurves fs transparent solid 0.2 noborder lc i notitle, \
       for [i=1:ns] f every ::1 using 1:(column(3*i-1)) with linespoints lw 2 pt 7 ps 0.5 lc i title label(i)
}
unset multiplot
