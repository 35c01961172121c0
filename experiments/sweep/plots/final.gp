# Final values vs the sweep parameter (Figs. 8-10 style): per scheme the mean
# over seeds of each run's last episodes, with 95% CI bars, one panel per metric.
# airs_sweep aggregate runs it as
#   gnuplot -e "dir='OUT'; param='N_A'; categorical=0; title='...'; nm=2; metric1='reward'; ylabel1='...'; ..." final.gp
# reading OUT/final_<metric>.csv (<param>, then <scheme>_mean, _ci95, _n per scheme)
# and OUT/schemes.txt; writes OUT/final.png. categorical=1: values that are not
# numbers, evenly spaced and labelled.
set terminal pngcairo size (440*nm+60),460 enhanced font "DejaVu Sans,11"
set output dir.'/final.png'
set datafile separator ','
set grid
set key top right noenhanced
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
labels = dir.'/schemes.txt'
ns = int(system("wc -l < '".labels."'"))
label(i) = system(sprintf("sed -n %dp '%s'", i, labels))
set multiplot layout 1,nm title title noenhanced
do for [k=1:nm] {
  f = dir.'/final_'.value(sprintf('metric%d', k)).'.csv'
  set xlabel param noenhanced
  set ylabel value(sprintf('ylabel%d', k)) noenhanced
  if (categorical) {
    plot for [i=1:ns] f every ::1 using 0:(column(3*i-1)):(column(3*i)):xtic(1) with yerrorlines lw 2 pt 7 lc i title label(i)
  } else {
    plot for [i=1:ns] f every ::1 using 1:(column(3*i-1)):(column(3*i)) with yerrorlines lw 2 pt 7 lc i title label(i)
  }
}
unset multiplot
