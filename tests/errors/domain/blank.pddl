  

  ; only a comment
