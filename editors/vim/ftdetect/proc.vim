" procc scene files
autocmd BufRead,BufNewFile *.proc setfiletype proc
